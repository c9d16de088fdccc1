/* CLIP config.json: clip_config_load (text_config / vision_config and the legacy *_dict
 * overrides), then the checks and the writer a loaded config goes through. */
#include <stdlib.h>

#include "harness_util.h"
#include "nn/clip_weights.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    char path[4200];
    fuzz_write("config.json", data, size, path, sizeof path);
    clip_config cfg;
    if (clip_config_load(path, &cfg) == T2S_OK && clip_config_check(&cfg, path) == T2S_OK)
        free(clip_config_to_json(&cfg));
    return 0;
}
