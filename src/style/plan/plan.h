/* `stylize --plan`: what a run will need before it runs. Per stage of stages.def, the predicted
 * peak device memory and time on this device, from the scene's face and object counts and the
 * settings (sizes, views, iterations, CLIP or not), through the cost model of plan_model.def:
 *   bytes(stage)   = resident + Σ_k mem_k · m_k(stage)          (the allocator's own accounting:
 *                                                                 summary.json peak_device_bytes_by_stage)
 *   seconds(stage) = device_s · Σ_k dev_k · t_k(stage) + host_s · host · h(stage)
 * m_k, t_k, h are the stage's work counts (bytes it allocates per face and per pixel; t1 pixels and
 * t2 faces it renders, t3 its object-steps, t4 the pixels CLIP encodes; faces its host code walks;
 * plan.c says which); the coefficients were fitted by tools/plan_fit.py on measured runs
 * (docs/plan.md). device_s and host_s are this
 * device's calibration against the machine the model was fitted on (plan_calib.c): the seconds of
 * one fixed render set and one fixed host segmentation, divided by what they took there, each as on
 * an idle machine; the times are then divided by the share of the CPUs a run gets now. */
#ifndef T2S_STYLE_PLAN_PLAN_H
#define T2S_STYLE_PLAN_PLAN_H

#include "gpu/gpu.h"
#include "io/scene.h"
#include "style/settings.h"
#include "style/stylize.h"

#define T2S_PLAN_MEM_TERMS 5  /* m_0 = 1, m_1..m_4 */
#define T2S_PLAN_DEV_TERMS 5  /* t_0 = 1, t_1 .. t_4 */

typedef struct t2s_plan_calib {
    double device_s, host_s;   /* this device's calibration workloads, seconds, as on an idle machine */
    double device_ratio, host_ratio; /* against the fitted machine's (plan_model.def) */
    double cpu_share;          /* the share of the CPUs a run gets now, (0, 1] (measured by every plan) */
    double calib_cpu_share;    /* the same when the calibration was measured */
    double device_load, host_load; /* what the load now multiplies the times by: 1 / cpu_share (the
                                      device's only on a CPU device) */
    int from_cache;
    char path[1024];           /* the cache file ("" when there is no cache folder) */
} t2s_plan_calib;

typedef struct t2s_plan_stage {
    int runs;                  /* 0: not selected, or skipped (the detail stage without CLIP) */
    int fitted;                /* 0: plan_model.def has no data for the stage (all its coefficients 0):
                                  its figures are unknown, not zero */
    double m[T2S_PLAN_MEM_TERMS], t[T2S_PLAN_DEV_TERMS], h; /* the work counts */
    double bytes;              /* predicted peak device bytes while the stage runs (resident included) */
    double seconds;            /* predicted; negative when not calibrated */
    double idle_seconds;       /* the same on an idle machine: what two plans compare when their
                                  loads differ */
} t2s_plan_stage;

typedef struct t2s_plan {
    t2s_plan_stage stage[T2S_N_STAGES];
    double resident_bytes;     /* in use before the job (CLIP weights, a batch's earlier jobs' caches) */
    double peak_bytes, seconds; /* max over the stages; sum (negative when not calibrated) */
    double idle_seconds;       /* the sum on an idle machine */
    double heap_bytes;         /* what the run may use: plan.heap_mib, else the device-local heaps */
    double max_binding_bytes;  /* maxStorageBufferRange: the largest buffer one dispatch binds */
    int heap_from_setting;
    int calibrated;
    t2s_plan_calib calib;
    uint32_t n_objects, n_structure;
    uint64_t faces_scene, faces_objects, faces_max_object;
    char device[256];
} t2s_plan;

/* The memory half of the plan (no measurement): what t2s_stylize checks before any work.
 * clip_image_size: the loaded CLIP model's image size, 0 without CLIP. */
void t2s_plan_make(gpu_ctx *g, const t2s_scene *scene, const t2s_settings *S, uint32_t clip_image_size, t2s_plan *out);
/* The device's calibration: read from the cache (keyed by the device and the build's shaders), or
 * measured (about a second on lavapipe) and cached; force: measure even when cached. */
t2s_status t2s_plan_calibrate(gpu_ctx *g, int force, t2s_plan_calib *out);
/* Fill in the times of a plan made by t2s_plan_make. */
void t2s_plan_add_times(t2s_plan *p, const t2s_plan_calib *cal);
/* 0 when the predicted peak fits the heap, else 1 with a one-line reason in msg. */
int t2s_plan_over_heap(const t2s_plan *p, char *msg, size_t n);

/* The table `stylize --plan` prints, and its JSON (malloc'd; NULL when out of memory). */
char *t2s_plan_table(const t2s_plan *p, const char *title);
char *t2s_plan_json(const t2s_plan *p);

/* `stylize --plan`: load and check the job's inputs as a run would (nothing is written), then plan
 * it on shared's device, calibrated (recalibrate: measure again). */
t2s_status t2s_stylize_plan(const t2s_shared *shared, const t2s_job *job, int recalibrate, t2s_plan *out);

#endif
