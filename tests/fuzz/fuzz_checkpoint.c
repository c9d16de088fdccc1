/* Checkpoint files: t2s_ckpt_load (magic, entry count, names, sizes, FNV-1a hashes, padding),
 * then the lookups a resumed run makes. */
#include "harness_util.h"
#include "style/checkpoint.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    char path[4200];
    fuzz_write("run.ckpt", data, size, path, sizeof path);
    t2s_ckpt c;
    if (t2s_ckpt_load(&c, path) == T2S_OK) {
        uint64_t v;
        float f[4];
        t2s_ckpt_get_u64(&c, "stage", &v, path);
        t2s_ckpt_read_exact(&c, "params", f, sizeof f, path);
        t2s_ckpt_free(&c);
    }
    return 0;
}
