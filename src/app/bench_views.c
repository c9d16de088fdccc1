/* Fresh views every step against two fixed view sets, side by side: the detail stage trained on
 * one object (the demo chair; the third-party SheenChair from the shared data folder when it is
 * there), colour-only and with a small random CLIP model, reporting how much the loss fell on
 * the training views and on 16 held-out views. Each row's gpu_ms is the whole job; the figures
 * are in the row's note. A model that only fits the views it saw improves the train views and
 * not the held-out ones. */
#define _POSIX_C_SOURCE 200809L
#include <cjson/cJSON.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include "app/bench.h"
#include "core/fs.h"
#include "nn/clip_random.h"
#include "style/loss/clip_guide.h"
#include "style/stylize.h"

static t2s_status run_case(bench_ctx *b, const char *tmp, const char *object, const char *mesh, t2s_clip_guide *clip,
                           int fresh)
{
    char scene[1200], out[1200], json[2400], cfg[1200], target[4200];
    snprintf(target, sizeof target, "%s/assets/demo/target.png", t2s_data_dir());
    snprintf(scene, sizeof scene, "%s/%s.json", tmp, object);
    snprintf(json, sizeof json, "{\"name\": \"%s\", \"objects\": [{\"id\": \"%s\", \"mesh\": \"%s\", \"class\": \"chair\"}]}\n",
             object, object, mesh);
    T2S_TRY(t2s_write_file_atomic(scene, json, strlen(json)));
    snprintf(out, sizeof out, "%s/%s_%s_%s", tmp, object, clip ? "clip" : "colour", fresh ? "fresh" : "fixed");
    t2s_job job = {.scene = scene, .target = target, .style = "mid-century",
                   .out_dir = out};
    T2S_TRY(t2s_settings_preset(&job.settings, "tiny"));
    snprintf(cfg, sizeof cfg, "{\"views\": {\"fresh\": %s, \"heldout\": 16}, \"detail\": {\"without_clip\": true, "
                              "\"iterations\": %d, \"lr\": 0.002}}", fresh ? "true" : "false", b->quick ? 40 : 150);
    T2S_TRY(t2s_settings_apply_json(&job.settings, cfg, "bench views"));
    T2S_TRY(t2s_settings_parse_stages("parts,base,detail", &job.settings.stages_mask));
    t2s_shared sh = {.gpu = b->gpu, .clip = clip};
    t2s_job_result res;
    T2S_TRY(t2s_stylize(&sh, &job, &res));
    char path[1300], *text;
    size_t n;
    snprintf(path, sizeof path, "%s/summary.json", out);
    T2S_TRY(t2s_read_file(path, &text, &n));
    cJSON *sum = cJSON_Parse(text);
    free(text);
    const cJSON *v = cJSON_GetObjectItem(
        cJSON_GetArrayItem(cJSON_GetObjectItem(cJSON_GetObjectItem(sum, "losses"), "objects"), 0), "detail_views");
    if (!v) { cJSON_Delete(sum); return t2s_fail(T2S_E_RUNTIME, "%s: no detail_views", path); }
    double train = cJSON_GetObjectItem(v, "train_before")->valuedouble - cJSON_GetObjectItem(v, "train_after")->valuedouble;
    double held = cJSON_GetObjectItem(v, "heldout_before")->valuedouble - cJSON_GetObjectItem(v, "heldout_after")->valuedouble;
    cJSON_Delete(sum);
    char name[64], shape[96];
    snprintf(name, sizeof name, "%s %s", clip ? "clip" : "colour", fresh ? "fresh" : "fixed");
    snprintf(shape, sizeof shape, "%s detail x%d", object, b->quick ? 40 : 150);
    bench_result *r = bench_add(b, name, shape, 1e3 * res.seconds, 0, "", -1, -1);
    snprintf(r->note, sizeof r->note, "loss fell: train %.5f, held-out %.5f (ratio %.2f)", train, held,
             train != 0 ? held / train : 0.0);
    fprintf(stderr, "bench views %s %s: train-view loss fell %.5f, held-out %.5f\n", name, shape, train, held);
    return T2S_OK;
}

int bench_views(bench_ctx *b)
{
    char tmp[] = "/tmp/t2s-bench-views-XXXXXX", shared[4096], sheen[4600], model[64], cmd[9000], chair[4200];
    if (!mkdtemp(tmp)) return t2s_fail(T2S_E_RUNTIME, "bench views: cannot make a temporary folder"), 1;
    const char *sd = bench_shared_dir(shared, sizeof shared);
    snprintf(chair, sizeof chair, "%s/assets/demo/chair.obj", t2s_data_dir());
    const char *objects[2][2] = {{"demo_chair", chair}, {"sheen_chair", NULL}};
    if (sd) {
        snprintf(sheen, sizeof sheen, "%s/models/SheenChair/glTF/SheenChair.gltf", sd);
        objects[1][1] = sheen;
    } else {
        fprintf(stderr, "bench views: no shared data folder: the SheenChair rows are left out\n");
    }
    /* a small random CLIP of the ViT-B/32 family, with the real tokenizer files */
    t2s_clip_guide *clip = NULL;
    snprintf(model, sizeof model, "%s/clip", tmp);
    if (sd) {
        clip_config cfg;
        clip_config_small(&cfg, 64, 2, 2, 64, 49408);
        t2s_status s = clip_random_write(model, &cfg, 11, CLIP_NAMING_HF, CLIP_DTYPE_F32);
        snprintf(cmd, sizeof cmd, "cp '%s/clip_tokenizer/vocab.json' '%s/clip_tokenizer/merges.txt' '%s/'", sd, sd, model);
        if (s == T2S_OK && system(cmd) == 0) s = t2s_clip_guide_open(b->gpu, model, 0, &clip);
        if (s != T2S_OK) return 1;
    } else {
        fprintf(stderr, "bench views: no CLIP tokenizer files: the CLIP rows are left out\n");
    }
    t2s_status s = T2S_OK;
    for (int o = 0; o < 2 && s == T2S_OK; o++) {
        if (!objects[o][1]) continue;
        for (int with_clip = 0; with_clip < 2 && s == T2S_OK; with_clip++) {
            if (with_clip && !clip) continue;
            for (int fresh = 0; fresh < 2 && s == T2S_OK; fresh++)
                s = run_case(b, tmp, objects[o][0], objects[o][1], with_clip ? clip : NULL, fresh);
        }
    }
    t2s_clip_guide_close(clip);
    snprintf(cmd, sizeof cmd, "rm -rf '%s'", tmp);
    if (system(cmd) != 0) fprintf(stderr, "bench views: could not remove %s\n", tmp);
    return s == T2S_OK ? 0 : 1;
}
