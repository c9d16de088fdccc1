/* The stylize settings file (--config JSON): t2s_settings_apply_json over the tiny preset, then
 * the JSON writer the run log uses. Accepted settings must survive their own JSON: applying the
 * written text again gives the same text (a wrapped-around integer would be written negative
 * and rejected, which the sanitizers of the gcc ASan build would not see). */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "harness_util.h"
#include "style/settings.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    char *text = malloc(size + 1);
    if (!text) return 0;
    memcpy(text, data, size);
    text[size] = 0;
    fuzz_dir(); /* quiet log */
    t2s_settings s, again;
    if (t2s_settings_preset(&s, "tiny") != T2S_OK || t2s_settings_preset(&again, "tiny") != T2S_OK) abort();
    if (t2s_settings_apply_json(&s, text, "fuzz.json") == T2S_OK) {
        char *json = t2s_settings_to_json(&s), *json2 = NULL;
        if (!json) abort();
        if (t2s_settings_apply_json(&again, json, "written") != T2S_OK || !(json2 = t2s_settings_to_json(&again)) ||
            strcmp(json, json2)) {
            fprintf(stderr, "fuzz_settings: accepted settings do not read back: %s\n", t2s_last_error());
            abort();
        }
        free(json);
        free(json2);
    }
    free(text);
    return 0;
}
