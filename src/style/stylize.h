/* `text2scene stylize`: the whole Text2Scene method on one scene, and the pieces `batch`
 * shares across jobs (the device, the CLIP model, the text-embedding cache; geometry products
 * are cached on disk by mesh hash). */
#ifndef T2S_STYLE_STYLIZE_H
#define T2S_STYLE_STYLIZE_H

#include <signal.h>

#include "core/status.h"
#include "gpu/gpu.h"
#include "style/job/runlog.h"
#include "style/settings.h"

/* How a job treats what an earlier run left in its output folder. The resume key is the
 * inputs hash: the scene and mesh files, the target, the style text, the settings (but not the
 * stage selection), the CLIP weights (and fp16) and the user materials. */
typedef enum t2s_resume_mode {
    T2S_RESUME_NO = 0,  /* start over (stylize without --resume) */
    T2S_RESUME_YES = 1, /* continue the checkpoint; an error when there is none or its key differs */
    T2S_RESUME_AUTO = 2 /* batch: skip a finished run with the same key, continue a checkpoint with the
                         * same key, otherwise start over (result.note says which and why) */
} t2s_resume_mode;

typedef struct t2s_job {
    const char *scene;        /* manifest .json or labeled .glb */
    const char *target;       /* target image */
    const char *style;        /* "mid-century" (prompts say "<style> style") */
    const char *out_dir;
    const char *materials_dir; /* extra texture images for the structure library, or NULL */
    int resume;               /* t2s_resume_mode: fresh, continue out_dir/checkpoint.t2s, or auto (batch) */
    double lock_stale_s;      /* a lock on out_dir older than this whose holder is gone is taken over
                               * (core/runlock.h); 0: T2S_LOCK_STALE or the default */
    int label_from_names;
    t2s_settings settings;
} t2s_job;

/* What a job shares with the other jobs of a batch. */
typedef struct t2s_shared {
    gpu_ctx *gpu;
    struct t2s_clip_guide *clip; /* CLIP model on the device, or NULL: colour-guided only */
    const char *clip_dir;
    int clip_fp16;            /* CLIP linear weights stored as fp16 (--clip-fp16 / T2S_CLIP_FP16) */
    t2s_progress_fn progress; /* may be NULL */
    void *progress_user;
    volatile sig_atomic_t *interrupted; /* the signal asking to stop (SIGTERM, SIGINT), or 0: a job
                               * seeing it writes a checkpoint at once and returns T2S_E_INTERRUPTED */
} t2s_shared;

typedef struct t2s_job_result {
    double seconds;
    double stage_seconds[T2S_N_STAGES]; /* per stage, in run order (style/stages.def) */
    double hist_before, hist_after; /* L_hist of the scene renders vs the target */
    double base_loss;         /* last stage-3 loss (L_hist, + CLIP terms when on); -1 when not run */
    uint64_t peak_device_bytes;
    uint64_t stage_peak_bytes[T2S_N_STAGES]; /* each stage's own high-water mark of device memory (what was
                               * in use when it began included); 0 for a stage restored or not run */
    int skipped;              /* T2S_RESUME_AUTO: already finished with the same key; nothing ran (the
                               * figures above are read back from its summary.json) */
    int resumed;              /* continued from a checkpoint */
    char note[512];           /* what happened to an earlier run's files or lock, or "" */
    char error[512];          /* empty on success */
} t2s_job_result;

/* Validate every input first (scene, meshes, labels, target image, settings), then run the
 * selected stages with checkpoints, then write the output directory. */
t2s_status t2s_stylize(const t2s_shared *shared, const t2s_job *job, t2s_job_result *result);

/* For a stop that cannot wait any longer (another thread; the caller exits right after): waits
 * for a checkpoint being written to finish, removes the running job's output temporaries and
 * its run lock, and blocks every later checkpoint and output write. The last checkpoint on
 * disk stays whole. */
void t2s_stylize_abandon(void);

#endif
