#define _POSIX_C_SOURCE 200809L
#include "core/fs.h"

#include <ctype.h>
#include <errno.h>
#include <pthread.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

t2s_status t2s_read_file(const char *path, char **data, size_t *size)
{
    *data = NULL;
    *size = 0;
    FILE *f = fopen(path, "rb");
    if (!f) return t2s_fail(T2S_E_INPUT, "%s: cannot open: %s", path, strerror(errno));
    if (fseek(f, 0, SEEK_END) != 0) { fclose(f); return t2s_fail(T2S_E_INPUT, "%s: cannot seek", path); }
    long n = ftell(f);
    if (n < 0) { fclose(f); return t2s_fail(T2S_E_INPUT, "%s: not a regular file", path); }
    rewind(f);
    char *buf = malloc((size_t)n + 1);
    if (!buf) { fclose(f); return t2s_fail(T2S_E_RUNTIME, "%s: out of memory (%ld bytes)", path, n); }
    if (n > 0 && fread(buf, 1, (size_t)n, f) != (size_t)n) {
        free(buf);
        fclose(f);
        return t2s_fail(T2S_E_INPUT, "%s: read failed", path);
    }
    fclose(f);
    buf[n] = 0;
    *data = buf;
    *size = (size_t)n;
    return T2S_OK;
}

t2s_status t2s_write_file_atomic(const char *path, const void *data, size_t size)
{
    char tmp[4096];
    snprintf(tmp, sizeof tmp, "%s.tmp.%ld", path, (long)getpid());
    FILE *f = fopen(tmp, "wb");
    if (!f) return t2s_fail(T2S_E_RUNTIME, "%s: cannot write: %s", path, strerror(errno));
    int ok = size == 0 || fwrite(data, 1, size, f) == size;
    ok = (fflush(f) == 0) && ok;
    ok = (fsync(fileno(f)) == 0) && ok;
    ok = (fclose(f) == 0) && ok;
    if (!ok || rename(tmp, path) != 0) {
        int e = errno;
        unlink(tmp);
        return t2s_fail(T2S_E_RUNTIME, "%s: write failed: %s", path, strerror(e));
    }
    return T2S_OK;
}

t2s_status t2s_mkdir_p(const char *path)
{
    char buf[4096];
    size_t n = strlen(path);
    if (n == 0 || n >= sizeof buf) return t2s_fail(T2S_E_USAGE, "bad directory path '%s'", path);
    memcpy(buf, path, n + 1);
    for (size_t i = 1; i <= n; i++) {
        if (buf[i] == '/' || buf[i] == 0) {
            char c = buf[i];
            buf[i] = 0;
            if (mkdir(buf, 0777) != 0 && errno != EEXIST)
                return t2s_fail(T2S_E_RUNTIME, "%s: cannot create directory: %s", buf, strerror(errno));
            buf[i] = c;
        }
    }
    struct stat st;
    if (stat(path, &st) != 0 || !S_ISDIR(st.st_mode))
        return t2s_fail(T2S_E_RUNTIME, "%s: not a directory", path);
    return T2S_OK;
}

int t2s_cache_dir(const char *sub, char *out, size_t out_size)
{
    const char *xdg = getenv("XDG_CACHE_HOME");
    const char *home = getenv("HOME");
    if (xdg && *xdg) snprintf(out, out_size, "%s/text2scene%s%s", xdg, sub ? "/" : "", sub ? sub : "");
    else if (home && *home) snprintf(out, out_size, "%s/.cache/text2scene%s%s", home, sub ? "/" : "", sub ? sub : "");
    else return 0;
    return t2s_mkdir_p(out) == T2S_OK;
}

void t2s_path_join(char *out, size_t out_size, const char *dir, const char *rel)
{
    if (rel[0] == '/' || !dir || !dir[0] || !strcmp(dir, ".")) snprintf(out, out_size, "%s", rel);
    else snprintf(out, out_size, "%s/%s", dir, rel);
}

void t2s_path_dirname(char *out, size_t out_size, const char *path)
{
    const char *slash = strrchr(path, '/');
    if (!slash) { snprintf(out, out_size, "."); return; }
    if (slash == path) { snprintf(out, out_size, "/"); return; }
    snprintf(out, out_size, "%.*s", (int)(slash - path), path);
}

const char *t2s_path_ext(const char *path, char *buf, size_t buf_size)
{
    const char *slash = strrchr(path, '/');
    const char *dot = strrchr(path, '.');
    size_t i = 0;
    if (dot && (!slash || dot > slash))
        for (const char *p = dot + 1; *p && i + 1 < buf_size; p++) buf[i++] = (char)tolower((unsigned char)*p);
    buf[i] = 0;
    return buf;
}

char *t2s_path_stem(const char *path)
{
    const char *slash = strrchr(path, '/');
    const char *b = slash ? slash + 1 : path;
    const char *dot = strrchr(b, '.');
    size_t n = dot && dot != b ? (size_t)(dot - b) : strlen(b);
    char *p = malloc(n + 1);
    if (!p) return NULL;
    memcpy(p, b, n);
    p[n] = 0;
    return p;
}

#ifndef T2S_SOURCE_DIR
static char data_dir[4096];
static void find_data_dir(void)
{
    char exe[4000], bin[4000];
    ssize_t n = readlink("/proc/self/exe", exe, sizeof exe - 1);
    exe[n > 0 ? n : 0] = 0;
    t2s_path_dirname(bin, sizeof bin, n > 0 ? exe : ".");
    snprintf(data_dir, sizeof data_dir, "%s/../share/text2scene", bin);
}
#endif

const char *t2s_data_dir(void)
{
#ifdef T2S_SOURCE_DIR
    return T2S_SOURCE_DIR;
#else
    static pthread_once_t once = PTHREAD_ONCE_INIT;
    pthread_once(&once, find_data_dir);
    return data_dir;
#endif
}
