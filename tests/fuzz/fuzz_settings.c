/* The stylize settings file (--config JSON): t2s_settings_apply_json over the tiny preset,
 * then the JSON writer the run log uses. */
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
    t2s_settings s;
    if (t2s_settings_preset(&s, "tiny") != T2S_OK) abort();
    if (t2s_settings_apply_json(&s, text, "fuzz.json") == T2S_OK) free(t2s_settings_to_json(&s));
    free(text);
    return 0;
}
