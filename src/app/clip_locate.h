/* Where the CLIP weights come from, in this order: the --clip flag, else T2S_CLIP (set but
 * empty: none), else the folder tools/get-clip.sh downloads into,
 * ${XDG_DATA_HOME:-~/.local/share}/text2scene/clip-vit-base-patch32, when it exists. */
#ifndef T2S_APP_CLIP_LOCATE_H
#define T2S_APP_CLIP_LOCATE_H

#include <stddef.h>

typedef enum app_clip_source { APP_CLIP_NONE = 0, APP_CLIP_FLAG, APP_CLIP_ENV, APP_CLIP_DEFAULT } app_clip_source;

typedef struct app_clip_location {
    app_clip_source source;
    char dir[1024];         /* the folder to use; "" when source is NONE */
    char default_dir[1024]; /* the default folder ("" when neither XDG_DATA_HOME nor HOME is set) */
} app_clip_location;

void app_clip_locate(const char *flag, app_clip_location *loc);
/* "flag", "env", "default", "none" (the JSON names); the text form is app_clip_source_text. */
const char *app_clip_source_name(app_clip_source s);
const char *app_clip_source_text(app_clip_source s); /* "--clip", "T2S_CLIP", "the default folder", "none" */

/* 1 when dir holds what loading needs (config.json that parses, model.safetensors, a
 * tokenizer: vocab.json + merges.txt or bpe_simple_vocab_16e6.txt.gz); else 0 and why. */
int app_clip_usable(const char *dir, char *why, size_t why_size);

/* The folder stylize / batch load, or NULL for colour-only. A folder given by flag or
 * environment is returned as is (loading it reports its problems as errors); the default
 * folder is used when usable (one line on stderr says so), and when unusable one line says
 * why and NULL is returned, so a half-finished download does not stop a run. */
const char *app_clip_for_run(const char *flag, app_clip_location *loc);

#endif
