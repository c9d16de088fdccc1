/* `stylize --plan` and `batch --plan`: plan jobs on this device without running them. */
#ifndef T2S_APP_PLAN_PRINT_H
#define T2S_APP_PLAN_PRINT_H

#include "style/stylize.h"

/* Opens the device (and CLIP, as a run would), plans each job, prints one table per job (json: one
 * JSON document: the plan, or for several jobs {"jobs": [...], "peak_bytes", "seconds"}) and
 * returns the exit code: 0 when every job could be planned (a plan that does not fit still says
 * so and exits 0), 1 when a job's inputs fail the checks a run makes first. */
int app_print_plan(const char *cmd, const char *clip, int clip_fp16, const t2s_job *const *jobs, int n, int json,
                   int recalibrate);

#endif
