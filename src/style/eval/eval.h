/* `text2scene eval`: quality metrics of a finished run, recomputed on pinned views of the run's
 * exported scene.glb (what the user gets), plus what summary.json recorded. docs/eval.md has every
 * metric's formula, the eval.json schema, the distractor prompts and the tie rules.
 *
 * Pinned views: per object `views` cameras from the paper's object-view distribution (hemisphere of
 * radius 2 around the object's unit box, elevation U(10°, 80°), azimuth N(front, (π/4)²)) and
 * `scene_views` poses inside the room, all drawn from T2S_EVAL_VIEW_SEED and the object's id, never
 * from the run's seed: two runs of the same scene are scored on the same views. */
#ifndef T2S_STYLE_EVAL_EVAL_H
#define T2S_STYLE_EVAL_EVAL_H

#include <stddef.h>
#include <stdint.h>

#include "core/status.h"
#include "gpu/gpu.h"

struct cJSON;
struct t2s_clip_guide;

#define T2S_EVAL_VIEW_SEED 0x7e5a1e7a11ULL
#define T2S_EVAL_VERSION 1
/* --baseline: a metric regresses when it is worse than the baseline's by more than this share of
 * the baseline's value, and by more than T2S_EVAL_BASELINE_FLOOR in absolute terms */
#define T2S_EVAL_BASELINE_MARGIN 0.05
#define T2S_EVAL_BASELINE_FLOOR 1e-3

typedef struct t2s_eval_opts {
    uint32_t views;        /* per object; default 8 */
    uint32_t scene_views;  /* scene poses; default 8 */
    uint32_t size;         /* render size in pixels; default 224 (CLIP's input size) */
} t2s_eval_opts;

void t2s_eval_opts_default(t2s_eval_opts *o);

/* Evaluates the run folder: *out receives the eval.json document (cJSON_Delete it). clip may be
 * NULL: the CLIP rows then say "no weights". Errors name the folder and the missing file. */
t2s_status t2s_eval_run(gpu_ctx *g, struct t2s_clip_guide *clip, const char *run_dir, const t2s_eval_opts *o,
                        struct cJSON **out);

/* CLIP R-precision (R = 1) of n_img image embeddings among n_text prompt embeddings (dim floats
 * each, any norm): the share of images whose cosine with prompt `own` is strictly greater than
 * with every other prompt. A tie with a distractor counts as a miss. */
float t2s_eval_r_precision(const float *img_emb, uint32_t n_img, const float *text_emb, uint32_t n_text, uint32_t dim,
                           uint32_t own);

/* Distractor prompts of an object (class, style): the object's own prompt first, then its class in
 * every other style of the fixed list, then every other class of the fixed list in its style.
 * Returns the count written into prompts (each of `len` chars), at most cap. */
uint32_t t2s_eval_prompts(const char *cls, const char *style, char (*prompts)[160], uint32_t cap);

/* A metric of an eval.json document by path: scene.<m>, objects.max.<m>, objects.mean.<m>,
 * objects.<id>.<m>. 0 and *v when it is a number; -1 when the path names nothing; -2 when the
 * metric is there but not a number (e.g. "no weights"). */
int t2s_eval_value(const struct cJSON *eval, const char *path, double *v);

/* --require 'PATH OP NUMBER' (OP: <=, >=, <, >). Returns 1 met, 0 not met (msg says why and the
 * value; a metric without a value, such as a CLIP row without weights, is not met), -1 a malformed
 * expression or a path that names no metric (msg says which). */
int t2s_eval_require(const struct cJSON *eval, const char *expr, char *msg, size_t size);

/* --baseline: every metric of docs/eval.md's regression list present in both documents; appends
 * one line per regression to msg. Returns the number of regressions. */
int t2s_eval_regressions(const struct cJSON *eval, const struct cJSON *baseline, char *msg, size_t size);

#endif
