/* Every knob of `text2scene stylize`, with the presets (paper, fast, tiny, best) and JSON
 * overrides; the settings themselves are the rows of style/settings.def. The paper preset is
 * Text2Scene's method (CVPR 2023; docs/stylize.md audits it), none of this tool's additions; fast
 * is sized so the built-in demo finishes on a 2-core CPU with lavapipe in minutes; tiny is for
 * tests; best is the paper's sizes with the additions. */
#ifndef T2S_STYLE_SETTINGS_H
#define T2S_STYLE_SETTINGS_H

#include <stddef.h>
#include <stdint.h>

#include "core/status.h"

/* The optimisation settings of one stage: the fields of settings.def's T2S_STAGE_SETTING rows
 * (keys "<stage>.iterations", ...). */
typedef struct t2s_stage_settings {
    int iterations;      /* optimisation steps */
    int views;           /* renders per step */
    int size;            /* render size in pixels (square) */
    float lr;            /* Adam learning rate */
} t2s_stage_settings;

/* A member of each TYPE of settings.def. */
#define T2S_SETTING_MEMBER_INT(m) int m;
#define T2S_SETTING_MEMBER_U64(m) uint64_t m;
#define T2S_SETTING_MEMBER_FLOAT(m) float m;
#define T2S_SETTING_MEMBER_BOOL(m) int m;
#define T2S_SETTING_MEMBER_STR8(m) char m[8];

/* Every setting: one member per row of style/settings.def (its key, type, preset values,
 * whether it enters the resume key and what it means are there), and two that are not settings
 * of the table. */
typedef struct t2s_settings {
    char preset[16];           /* the preset's name; a config's "preset" key starts over from it */
#define T2S_SETTING(key, type, member, ...) T2S_SETTING_MEMBER_##type(member)
#define T2S_SETTINGS_STAGE(stage) t2s_stage_settings stage;
#define T2S_STAGE_SETTING(...)
#include "style/settings.def"
#undef T2S_SETTING
#undef T2S_SETTINGS_STAGE
#undef T2S_STAGE_SETTING
    int stages_mask;           /* T2S_STAGE_* bits of the selectable stages to run (--stages; style/stages.def) */
} t2s_settings;

/* The stages (style/stages.def): T2S_STAGE_I_<ID> their index in run order, T2S_N_STAGES their
 * count, T2S_STAGE_<ID> = 1 << index their bit in stages_mask, T2S_STAGE_ALL every selectable
 * one. */
enum {
#define T2S_STAGE(id, name, selectable) T2S_STAGE_I_##id,
#include "style/stages.def"
#undef T2S_STAGE
    T2S_N_STAGES
};
enum {
#define T2S_STAGE(id, name, selectable) T2S_STAGE_##id = 1 << T2S_STAGE_I_##id,
#include "style/stages.def"
#undef T2S_STAGE
    T2S_STAGE_ALL = 0
#define T2S_STAGE(id, name, selectable) | ((selectable) ? T2S_STAGE_##id : 0)
#include "style/stages.def"
#undef T2S_STAGE
};
/* The name of stage i (T2S_STAGE_I_*): "structure", ..., "output". */
const char *t2s_stage_name(int i);

/* The presets, settings.def's value columns. */
enum { T2S_N_PRESETS = 4 };
/* Fill s with a preset: "paper", "fast", "tiny" or "best". */
t2s_status t2s_settings_preset(t2s_settings *s, const char *name);
/* The preset a run takes without --preset: "best" on a GPU device, "fast" on a CPU device (the
 * device profile's is_cpu: a run at the paper's sizes takes hours to days on lavapipe). */
const char *t2s_settings_default_preset(int device_is_cpu);
/* Apply overrides from a JSON object (same keys as t2s_settings_to_json writes); unknown keys
 * and wrong types are errors naming the file and key. */
t2s_status t2s_settings_apply_json(t2s_settings *s, const char *json_text, const char *what);
t2s_status t2s_settings_apply_file(t2s_settings *s, const char *path);
/* Parse a comma-separated list of selectable stage names ("structure,parts,base,detail") into a
 * stage mask. */
t2s_status t2s_settings_parse_stages(const char *list, int *mask);
/* The selectable stages' names joined by sep ("structure, parts, base, detail"), cut to size. */
void t2s_stage_list(char *buf, size_t size, const char *sep);
/* A malloc'd JSON object with every setting (for log.jsonl, summary.json and the report): "preset"
 * first, then settings.def's keys in its row order. */
char *t2s_settings_to_json(const t2s_settings *s);
/* The same with every output-only setting (settings.def's RESUME column OUTPUT) zeroed: what the
 * resume key hashes, so two runs that differ only in how they export are the same job. */
char *t2s_settings_resume_json(const t2s_settings *s);
/* A malloc'd Markdown table of every setting (key, type, the presets' values, what the
 * reader allows, whether it enters the resume key, what it means), the one in docs/stylize.md;
 * NULL when out of memory. */
char *t2s_settings_doc_table(void);

#endif
