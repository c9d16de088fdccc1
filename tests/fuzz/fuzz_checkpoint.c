/* Checkpoint files: t2s_ckpt_load (magic, entry count, names, sizes, FNV-1a hashes, padding),
 * then the lookups a resumed run makes. A rejected file must be a T2S_E_INPUT error naming the
 * file (what `stylize --resume` prints). */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "harness_util.h"
#include "style/job/checkpoint.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    char path[4200];
    fuzz_write("run.ckpt", data, size, path, sizeof path);
    t2s_ckpt c;
    t2s_status st = t2s_ckpt_load(&c, path);
    if (st != T2S_OK) {
        if (st != T2S_E_INPUT || !strstr(t2s_last_error(), path)) {
            fprintf(stderr, "fuzz_checkpoint: status %d, message '%s'\n", (int)st, t2s_last_error());
            abort();
        }
        return 0;
    }
    uint64_t v;
    float f[4];
    t2s_ckpt_get_u64(&c, "stage", &v, path);
    t2s_ckpt_read_exact(&c, "params", f, sizeof f, path);
    t2s_ckpt_free(&c);
    return 0;
}
