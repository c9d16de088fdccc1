/* `stylize --plan`: the job's inputs loaded and checked as t2s_stylize does before any work,
 * then planned; nothing is written but the calibration's cache entry. */
#include <string.h>

#include "style/loss/clip_guide.h"
#include "style/plan/plan.h"
#include "style/stylize_internal.h"

t2s_status t2s_stylize_plan(const t2s_shared *shared, const t2s_job *job, int recalibrate, t2s_plan *out)
{
    stz_ctx c = {.shared = shared, .job = job, .S = &job->settings, .gpu = shared->gpu, .clip = shared->clip};
    t2s_ckpt_init(&c.ckpt);
    t2s_scene_opts so = {.label_from_names = job->label_from_names};
    t2s_status s = t2s_scene_load(job->scene, &so, &c.scene);
    if (s == T2S_OK) s = stz_ctx_inputs(&c);
    t2s_plan_calib cal;
    if (s == T2S_OK) {
        t2s_plan_make(c.gpu, &c.scene, c.S, c.clip ? (uint32_t)c.clip->image_size : 0, out);
        if ((s = t2s_plan_calibrate(c.gpu, recalibrate, &cal)) == T2S_OK) t2s_plan_add_times(out, &cal);
    }
    stz_ctx_free(&c);
    return s;
}
