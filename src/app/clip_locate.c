#define _POSIX_C_SOURCE 200809L
#include "app/clip_locate.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include "core/fs.h"
#include "nn/clip_weights.h"

static int is_dir(const char *p)
{
    struct stat st;
    return stat(p, &st) == 0 && S_ISDIR(st.st_mode);
}

static int is_file(const char *dir, const char *name)
{
    char p[1200];
    struct stat st;
    t2s_path_join(p, sizeof p, dir, name);
    return stat(p, &st) == 0 && S_ISREG(st.st_mode) && st.st_size > 0;
}

void app_clip_locate(const char *flag, app_clip_location *loc)
{
    memset(loc, 0, sizeof *loc);
    /* XDG base directories: XDG_DATA_HOME only counts when absolute */
    const char *xdg = getenv("XDG_DATA_HOME"), *home = getenv("HOME");
    if (xdg && xdg[0] == '/') snprintf(loc->default_dir, sizeof loc->default_dir, "%s/text2scene/clip-vit-base-patch32", xdg);
    else if (home && *home)
        snprintf(loc->default_dir, sizeof loc->default_dir, "%s/.local/share/text2scene/clip-vit-base-patch32", home);
    const char *env = getenv("T2S_CLIP");
    if (flag && *flag) loc->source = APP_CLIP_FLAG, snprintf(loc->dir, sizeof loc->dir, "%s", flag);
    else if (env) {
        if (*env) loc->source = APP_CLIP_ENV, snprintf(loc->dir, sizeof loc->dir, "%s", env);
    } else if (loc->default_dir[0] && is_dir(loc->default_dir)) {
        loc->source = APP_CLIP_DEFAULT;
        snprintf(loc->dir, sizeof loc->dir, "%s", loc->default_dir);
    }
}

const char *app_clip_source_name(app_clip_source s)
{
    static const char *names[] = {"none", "flag", "env", "default"};
    return names[s];
}

const char *app_clip_source_text(app_clip_source s)
{
    static const char *names[] = {"none", "--clip", "T2S_CLIP", "the default folder"};
    return names[s];
}

int app_clip_usable(const char *dir, char *why, size_t why_size)
{
    why[0] = 0;
    char p[1200];
    clip_config cfg;
    if (!is_dir(dir)) snprintf(why, why_size, "not a folder");
    else if (!is_file(dir, "config.json")) snprintf(why, why_size, "no config.json");
    else if (!is_file(dir, "model.safetensors")) snprintf(why, why_size, "no model.safetensors");
    else if (!(is_file(dir, "vocab.json") && is_file(dir, "merges.txt")) && !is_file(dir, "bpe_simple_vocab_16e6.txt.gz"))
        snprintf(why, why_size, "no tokenizer (vocab.json + merges.txt)");
    else {
        t2s_path_join(p, sizeof p, dir, "config.json");
        if (clip_config_load(p, &cfg) != T2S_OK) snprintf(why, why_size, "%s", t2s_last_error());
    }
    return why[0] == 0;
}

const char *app_clip_for_run(const char *flag, app_clip_location *loc)
{
    app_clip_locate(flag, loc);
    if (loc->source != APP_CLIP_DEFAULT) return loc->source == APP_CLIP_NONE ? NULL : loc->dir;
    char why[600];
    if (!app_clip_usable(loc->dir, why, sizeof why)) {
        fprintf(stderr, "text2scene: the CLIP folder %s (the default) is unusable: %s; not using it "
                        "(tools/get-clip.sh --force downloads it again)\n", loc->dir, why);
        loc->source = APP_CLIP_NONE;
        loc->dir[0] = 0;
        return NULL;
    }
    fprintf(stderr, "text2scene: CLIP weights from %s (the default folder)\n", loc->dir);
    return loc->dir;
}
