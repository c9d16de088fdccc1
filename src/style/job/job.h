/* The job service of one stylize run (stz_: the stylize module's private prefix, see
 * stylize_internal.h): the context's lifetime (job_ctx.c), and what every stage calls to save
 * its state, to learn whether to stop, and to write its outputs (job.c), without knowing the
 * other stages or the file that runs them (stylize.c); summary.json (job_summary.c).
 *
 * Checkpoints. A stage calls stz_maybe_checkpoint after every unit of work (an optimisation
 * step, one scored structure candidate). It writes the job checkpoint when the step count
 * reaches a multiple of checkpoint_every, when stz_checkpoint_interval() seconds of wall time
 * have passed since the last checkpoint, or when a stop was asked for (SIGTERM / SIGINT), so a
 * SIGKILL at any instant loses at most that interval plus one unit of work at any preset. The
 * state a stage saves must be complete: resuming from a checkpoint taken at any step gives the
 * same bytes as the run that was never stopped (the tests kill and resume at random instants).
 *
 * Outputs. Files a finished run leaves (scene.glb, report.html, renders, summary.json) are
 * written under temporary names (stz_output_begin) and renamed, in the order they were begun,
 * by stz_outputs_publish once everything is written; summary.json, begun last, marks a
 * finished run. A failed or stopped run removes its temporaries (stz_outputs_discard), so it
 * never leaves a finished-looking file. */
#ifndef T2S_STYLE_JOB_JOB_H
#define T2S_STYLE_JOB_JOB_H

#include <stddef.h>
#include <stdint.h>

#include "core/status.h"
#include "style/job/fault.h"

struct stz_ctx;
struct t2s_clip_guide;
struct cJSON;

typedef struct stz_output {
    char path[1200]; /* final name */
    char tmp[1216];  /* path + ".tmp", written first */
} stz_output;

/* The job's own bookkeeping, part of stz_ctx. */
typedef struct stz_run {
    double last_checkpoint_ms; /* monotonic clock of the last checkpoint (or the job's start) */
    stz_output *outputs;
    uint32_t n_outputs, cap_outputs;
    char lock_path[1100];      /* removed by t2s_stylize_abandon */
} stz_run;

/* Seconds of work between time-based checkpoints: T2S_CHECKPOINT_SECONDS when set (a number
 * >= 0; 0 checkpoints after every unit of work), else 30. Not a setting: when a checkpoint is
 * written never changes the results, so it is not part of the resume key either. */
double stz_checkpoint_interval(void);

/* Make c the job the stop path (t2s_stylize_abandon) cleans up after; lock_path is its run lock. */
void stz_job_attach(struct stz_ctx *c, const char *lock_path);
void stz_job_detach(struct stz_ctx *c);

/* Write c->ckpt now, atomically (the stages put their entries first). */
t2s_status stz_checkpoint(struct stz_ctx *c);
/* True when a stop was asked for (SIGTERM / SIGINT): save a checkpoint and return
 * T2S_E_INTERRUPTED. */
int stz_interrupted(const struct stz_ctx *c);

/* Puts the stage's in-progress state into c->ckpt. */
typedef t2s_status (*stz_save_fn)(struct stz_ctx *c, void *user);
/* After unit of work `step` (counted from 1) of `stage`: when a checkpoint is due (see above;
 * every <= 0: no step rule), save(c, user) then stz_checkpoint; then, when a stop was asked
 * for, T2S_E_INTERRUPTED with a line naming the stage. Fault points "<stage>_put:<step>"
 * (state complete in memory, not yet on disk) and "<stage>:<step>" (after the checkpoint). */
t2s_status stz_maybe_checkpoint(struct stz_ctx *c, const char *stage, int step, int every, stz_save_fn save, void *user);
/* The stop check of work that has nothing new to save (setting up, between units whose state
 * is already in the checkpoint): T2S_E_INTERRUPTED after writing the checkpoint. */
t2s_status stz_check_stop(struct stz_ctx *c, const char *stage);

/* Begin output `path`: tmp receives the temporary name to write instead (path + ".tmp"). */
t2s_status stz_output_begin(struct stz_ctx *c, const char *path, char *tmp, size_t tmp_size);
/* Begin output c->out/name and write root to its temporary as JSON (root stays the caller's). */
t2s_status stz_output_json(struct stz_ctx *c, const char *name, const struct cJSON *root);
/* Rename every begun output to its final name, in order. */
t2s_status stz_outputs_publish(struct stz_ctx *c);
/* Remove the temporaries of the outputs begun and not yet published. */
void stz_outputs_discard(struct stz_ctx *c);

/* One "generalisation" event in log.jsonl: a term's train-view and held-out losses (round: the
 * part-discovery round, or -1). */
struct stz_generalisation;
void stz_log_generalisation(struct stz_ctx *c, const char *stage, uint32_t oi, int round, const struct stz_generalisation *g);

/* ---- the context's lifetime (job_ctx.c) ---- */

/* The job's inputs, its scene already in c->scene (c->shared, job, S, gpu and clip set): the
 * scene checked (objects with labels, valid meshes), the target loaded (sRGB) with its colour
 * histogram, the per-object and per-element state allocated. */
t2s_status stz_ctx_inputs(struct stz_ctx *c);
/* Its pieces. */
t2s_status stz_validate_scene(const struct stz_ctx *c);
t2s_status stz_target_histogram(struct stz_ctx *c); /* c->target (sRGB) loaded */
t2s_status stz_alloc_state(struct stz_ctx *c);      /* objects and structure arrays for c->scene */
/* Everything the result depends on (scene and mesh files, target, style, settings but the stage
 * mask and the export, the CLIP model (0: none), user materials, and the edits made to the
 * scene (compact JSON; NULL: none)): a resumed or edited run must be the same job. */
uint64_t stz_inputs_hash(const struct stz_ctx *c, uint64_t clip_model_hash, const char *edits_json);
/* The device a run's bytes depend on, as its checkpoint records it: the device's name (llvmpipe's
 * includes its vector width) and subgroup size. A checkpoint from another device is refused by
 * --resume (and restarted by an automatic resume): the same seed gives other bytes there. */
void stz_device_identity(const struct stz_ctx *c, char *buf, size_t size);
/* 1 when c->ckpt was made on another device than this one, its identity then in made_on (a
 * checkpoint without the entry is taken as this device's: 0); here: this device's identity. */
int stz_ckpt_other_device(const struct stz_ctx *c, char *made_on, size_t made_on_size, char *here, size_t here_size);
uint64_t stz_clip_model_hash(struct t2s_clip_guide *clip); /* 0 for NULL */
/* h mixed with the bytes of the file at path (with the path itself when it cannot be read). */
uint64_t stz_hash_file(uint64_t h, const char *path);
/* The scene file and every mesh file it names, in order (call right after loading, before edits). */
uint64_t stz_scene_files_hash(const struct stz_ctx *c);
/* How this run's outputs were made, as compact JSON (malloc'd; NULL when out of memory): what the
 * same inputs reproduce, so it is written into every exported glb's asset.extras without
 * changing a rerun's bytes (job/provenance.c; docs/eval.md lists the fields). */
char *stz_provenance_json(const struct stz_ctx *c);
/* Everything the context holds; a job that did not finish leaves no finished-looking file
 * (its output temporaries are removed). */
void stz_ctx_free(struct stz_ctx *c);

/* summary.json in c->out (job_summary.c); extra (consumed, may be NULL) goes in as "edit".
 * Written last: it publishes the outputs begun before it and then itself. */
t2s_status stz_write_summary(struct stz_ctx *c, struct cJSON *extra);

#endif
