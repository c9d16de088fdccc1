/* CLIP config.json: clip_config_load (text_config / vision_config and the legacy *_dict
 * overrides), the checks, and the writer; a config that passes must read back the same from
 * what clip_config_to_json wrote (clip_model_save writes it that way). */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "harness_util.h"
#include "nn/clip_weights.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    char path[4200];
    fuzz_write("config.json", data, size, path, sizeof path);
    clip_config cfg, again;
    if (clip_config_load(path, &cfg) == T2S_OK && clip_config_check(&cfg, path) == T2S_OK) {
        char *json = clip_config_to_json(&cfg);
        if (!json) abort();
        fuzz_write("written.json", json, strlen(json), path, sizeof path);
        free(json);
        if (clip_config_load(path, &again) != T2S_OK || memcmp(&cfg, &again, sizeof cfg)) {
            fprintf(stderr, "fuzz_clip_config: a checked config does not read back: %s\n", t2s_last_error());
            abort();
        }
    }
    return 0;
}
