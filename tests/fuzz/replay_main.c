/* Runs a fuzz harness once on every file named on the command line (folders: every regular
 * file in them, sorted), without libFuzzer: this is how the regression inputs and the seed
 * corpus run in every test run (ctest, also under ASan + UBSan in build-asan/). A missing
 * folder is an error, so a renamed corpus cannot silently test nothing. */
#define _XOPEN_SOURCE 700
#include <dirent.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include "harness_util.h"

static int run_file(const char *path)
{
    FILE *f = fopen(path, "rb");
    if (!f) { perror(path); return 1; }
    size_t cap = 1 << 16, n = 0;
    unsigned char *buf = malloc(cap);
    for (size_t r; buf && (r = fread(buf + n, 1, cap - n, f)) > 0;) {
        n += r;
        if (n == cap) buf = realloc(buf, cap *= 2);
    }
    fclose(f);
    if (!buf) { fprintf(stderr, "%s: out of memory\n", path); return 1; }
    LLVMFuzzerTestOneInput(buf, n);
    free(buf);
    return 0;
}

static int by_name(const struct dirent **a, const struct dirent **b) { return strcmp((*a)->d_name, (*b)->d_name); }

int main(int argc, char **argv)
{
    int runs = 0, errors = 0;
    for (int i = 1; i < argc; i++) {
        struct stat st;
        if (stat(argv[i], &st)) { perror(argv[i]); errors++; continue; }
        if (!S_ISDIR(st.st_mode)) { errors += run_file(argv[i]); runs++; continue; }
        struct dirent **names;
        int n = scandir(argv[i], &names, NULL, by_name);
        if (n < 0) { perror(argv[i]); errors++; continue; }
        for (int k = 0; k < n; k++) {
            char path[4096];
            snprintf(path, sizeof path, "%s/%s", argv[i], names[k]->d_name);
            if (!stat(path, &st) && S_ISREG(st.st_mode)) { errors += run_file(path); runs++; }
            free(names[k]);
        }
        free(names);
    }
    printf("%s: %d inputs run\n", argv[0], runs);
    if (!runs) { fprintf(stderr, "%s: no inputs\n", argv[0]); return 1; }
    return errors ? 1 : 0;
}
