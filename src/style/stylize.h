/* `text2scene stylize`: the whole Text2Scene method on one scene, and the pieces `batch`
 * shares across jobs (the device, the CLIP model, the text-embedding cache; geometry products
 * are cached on disk by mesh hash). */
#ifndef T2S_STYLE_STYLIZE_H
#define T2S_STYLE_STYLIZE_H

#include <signal.h>

#include "core/status.h"
#include "gpu/gpu.h"
#include "style/runlog.h"
#include "style/settings.h"

typedef struct t2s_job {
    const char *scene;        /* manifest .json or labeled .glb */
    const char *target;       /* target image */
    const char *style;        /* "mid-century" (prompts say "<style> style") */
    const char *out_dir;
    const char *materials_dir; /* extra texture images for the structure library, or NULL */
    int resume;               /* continue from out_dir/checkpoint.t2s */
    int label_from_names;
    t2s_settings settings;
} t2s_job;

/* What a job shares with the other jobs of a batch. */
typedef struct t2s_shared {
    gpu_ctx *gpu;
    void *clip;               /* CLIP model on the device, or NULL: colour-guided only */
    const char *clip_dir;
    int clip_fp16;            /* CLIP linear weights stored as fp16 (--clip-fp16 / T2S_CLIP_FP16) */
    t2s_progress_fn progress; /* may be NULL */
    void *progress_user;
    volatile sig_atomic_t *interrupted; /* set by SIGINT: stop after the next checkpoint */
} t2s_shared;

typedef struct t2s_job_result {
    double seconds;
    double stage_seconds[5];  /* structure, parts, base, detail, output */
    double hist_before, hist_after; /* L_hist of the scene renders vs the target */
    double base_loss;         /* last stage-3 loss (L_hist, + CLIP terms when on); -1 when not run */
    uint64_t peak_device_bytes;
    char error[512];          /* empty on success */
} t2s_job_result;

/* Validate every input first (scene, meshes, labels, target image, settings), then run the
 * selected stages with checkpoints, then write the output directory. */
t2s_status t2s_stylize(const t2s_shared *shared, const t2s_job *job, t2s_job_result *result);

#endif
