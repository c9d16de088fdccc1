/* `--plan`: the predicted peak device memory and time of each job (style/plan/plan.h). */
#include <cjson/cJSON.h>
#include <stdio.h>
#include <stdlib.h>

#include "app/app.h"
#include "app/clip_locate.h"
#include "app/plan_print.h"
#include "app/progress.h"
#include "style/plan/plan.h"

int app_print_plan(const char *cmd, const char *clip, int clip_fp16, const t2s_job *const *jobs, int n, int json,
                   int recalibrate)
{
    app_clip_location clip_loc;
    t2s_shared shared = {.clip_dir = app_clip_for_run(clip, &clip_loc), .clip_fp16 = clip_fp16};
    t2s_status s = app_open_shared(&shared);
    if (s != T2S_OK) return app_fail(cmd, s);
    cJSON *all = json && n != 1 ? cJSON_CreateArray() : NULL;
    double peak = 0, seconds = 0;
    int rc = EXIT_OK;
    for (int k = 0; k < n && rc == EXIT_OK; k++) {
        t2s_plan p;
        /* the first job measures the device when its calibration is not cached; the rest read it */
        if ((s = t2s_stylize_plan(&shared, jobs[k], recalibrate && k == 0, &p)) != T2S_OK) {
            rc = app_fail(cmd, s);
            break;
        }
        if (p.peak_bytes > peak) peak = p.peak_bytes;
        seconds += p.seconds;
        char *text = json ? t2s_plan_json(&p) : t2s_plan_table(&p, jobs[k]->scene);
        if (!text) { rc = app_fail(cmd, T2S_NOMEM("the plan's text")); break; }
        if (all) {
            cJSON *o = cJSON_Parse(text);
            if (o) cJSON_AddStringToObject(o, "scene", jobs[k]->scene), cJSON_AddStringToObject(o, "out", jobs[k]->out_dir);
            cJSON_AddItemToArray(all, o ? o : cJSON_CreateNull());
        } else {
            if (!json && n > 1) printf("job %d -> %s\n", k, jobs[k]->out_dir);
            fputs(text, stdout);
            if (json) fputc('\n', stdout);
        }
        free(text);
    }
    if (all && rc == EXIT_OK) {
        cJSON *root = cJSON_CreateObject();
        cJSON_AddItemToObject(root, "jobs", all);
        cJSON_AddNumberToObject(root, "peak_bytes", peak);
        cJSON_AddNumberToObject(root, "seconds", seconds);
        all = NULL;
        char *text = cJSON_Print(root);
        cJSON_Delete(root);
        if (!text) rc = app_fail(cmd, T2S_NOMEM("the plan's JSON"));
        else printf("%s\n", text), free(text);
    } else if (!json && n > 1 && rc == EXIT_OK) {
        printf("batch: %d jobs, one after another: about %.1f s, peak device memory %.1f MiB\n", n, seconds,
               peak / 1048576.0);
    }
    cJSON_Delete(all);
    int closed = app_close_shared(&shared);
    return rc != EXIT_OK ? rc : closed;
}
