/* CLIP weights: clip_model_load on a folder with a fixed tiny config.json (harness_fixtures.c)
 * and the input as model.safetensors (header JSON, dtypes, shapes, offsets). */
#include <stdio.h>
#include <stdlib.h>

#include "core/fs.h"
#include "harness_fixtures.h"
#include "harness_util.h"
#include "nn/clip_weights.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    static char dir[4200];
    if (!dir[0]) {
        snprintf(dir, sizeof dir, "%s/clip", fuzz_dir());
        if (fuzz_write_tiny_clip_config(dir)) abort();
    }
    char path[4300];
    snprintf(path, sizeof path, "%s/model.safetensors", dir);
    FILE *f = fopen(path, "wb");
    if (!f || (size && fwrite(data, 1, size, f) != size) || fclose(f)) abort();
    clip_model *m;
    if (clip_model_load(dir, &m) == T2S_OK) clip_model_free(m);
    return 0;
}
