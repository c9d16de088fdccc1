/* Scratch folder and file writing for the fuzz harnesses. */
#define _XOPEN_SOURCE 700
#include "harness_util.h"

#include <ftw.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "core/log.h"

static char dir[4096];

static int remove_entry(const char *path, const struct stat *st, int flag, struct FTW *ftw)
{
    (void)st; (void)flag; (void)ftw;
    remove(path);
    return 0;
}

static void remove_dir(void)
{
    if (dir[0]) nftw(dir, remove_entry, 16, FTW_DEPTH | FTW_PHYS);
}

const char *fuzz_dir(void)
{
    if (!dir[0]) {
        /* Every input goes through a file: in memory (/dev/shm) that is ~25x faster than /tmp
         * on a busy disk. */
        const char *base = getenv("T2S_FUZZ_TMPDIR");
        if (!base || !*base) base = access("/dev/shm", W_OK) == 0 ? "/dev/shm" : getenv("TMPDIR");
        snprintf(dir, sizeof dir, "%s/t2s-fuzz-XXXXXX", base && *base ? base : "/tmp");
        if (!mkdtemp(dir)) { perror("fuzz: mkdtemp"); abort(); }
        atexit(remove_dir);
        /* Warnings about odd-but-accepted input would flood the fuzzer's output. */
        t2s_log_set_level(T2S_LOG_ERROR);
    }
    return dir;
}

const char *fuzz_write(const char *name, const void *data, size_t size, char *out, size_t out_size)
{
    snprintf(out, out_size, "%s/%s", fuzz_dir(), name);
    FILE *f = fopen(out, "wb");
    if (!f || (size && fwrite(data, 1, size, f) != size) || fclose(f)) { perror(out); abort(); }
    return out;
}
