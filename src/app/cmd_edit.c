/* text2scene edit RUN_DIR --move/--rotate/--remove/--duplicate/--restyle ... [options] */
#define _POSIX_C_SOURCE 200809L
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "app/app.h"
#include "app/progress.h"
#include "style/edit.h"

static const char *usage_text =
    "usage: text2scene edit RUN_DIR EDIT... [options]\n"
    "  Edits a finished stylize run into a new run folder, without running it again (docs/edit.md).\n"
    "  Edits, applied in the order given (at least one):\n"
    "  --move ID X Y Z         put the object's anchor, the centre of the bottom of its bounding box,\n"
    "                          at X Y Z (metres, in the scene file's axes)\n"
    "  --rotate ID DEG         turn it DEG degrees about the vertical through its anchor,\n"
    "                          counter-clockwise seen from above (90 turns +z into +x)\n"
    "  --remove ID             drop the object\n"
    "  --duplicate ID NEW_ID --at X Y Z\n"
    "                          a copy with the same look, its anchor at X Y Z\n"
    "  --restyle ID --text TEXT\n"
    "                          new object text; retrains only this object's detail stage with the\n"
    "                          run's settings and seed (needs CLIP)\n"
    "  Options:\n"
    "  --out DIR               the new run folder (default RUN_DIR-edit<N>); must not exist\n"
    "  --refit-base            run stage 3 (base colours) again on the edited scene\n"
    "  --clip DIR              CLIP weights (or T2S_CLIP): for --restyle, and --refit-base of a run made\n"
    "                          with CLIP; other edits never load CLIP\n";

enum { MAX_EDITS = 256 };

static int parse_float(const char *s, float *out)
{
    char *end;
    if (!s || !*s) return 0;
    float v = strtof(s, &end);
    if (*end || !isfinite(v)) return 0;
    *out = v;
    return 1;
}

/* argv[*i] is the option; its arguments follow. */
static int parse_xyz(int argc, char **argv, int *i, const char *opt, float xyz[3])
{
    for (int k = 0; k < 3; k++) {
        const char *a = *i + 1 < argc ? argv[++*i] : NULL;
        if (!parse_float(a, &xyz[k]))
            return app_usage_error("edit", "%s: '%s' is not a finite number (expected X Y Z)", opt, a ? a : "(missing)");
    }
    return 0;
}

static int take(int argc, char **argv, int *i, const char *opt, const char *what, char *out, size_t size)
{
    const char *a = *i + 1 < argc ? argv[++*i] : NULL;
    if (!a || (a[0] == '-' && a[1] == '-')) return app_usage_error("edit", "%s needs %s", opt, what);
    if (strlen(a) >= size) return app_usage_error("edit", "%s: '%.40s...' is too long", opt, a);
    snprintf(out, size, "%s", a);
    return 0;
}

static int expect(int argc, char **argv, int *i, const char *opt, const char *next)
{
    if (*i + 1 < argc && !strcmp(argv[*i + 1], next)) { ++*i; return 0; }
    return app_usage_error("edit", "%s needs '%s' next", opt, next);
}

int cmd_edit(int argc, char **argv)
{
    static t2s_edit edits[MAX_EDITS];
    uint32_t n = 0;
    const char *run = NULL, *out = NULL, *clip = NULL;
    int refit = 0, rc;
    for (int i = 1; i < argc; i++) {
        const char *a = argv[i];
        if (app_is_help(a)) { fputs(usage_text, stdout); return EXIT_OK; }
        int is_edit = !strcmp(a, "--move") || !strcmp(a, "--rotate") || !strcmp(a, "--remove") ||
                      !strcmp(a, "--duplicate") || !strcmp(a, "--restyle");
        if (is_edit) {
            if (n == MAX_EDITS) return app_usage_error("edit", "more than %d edits", MAX_EDITS);
            t2s_edit *e = &edits[n++];
            memset(e, 0, sizeof *e);
            if ((rc = take(argc, argv, &i, a, "an object ID", e->id, sizeof e->id))) return rc;
            if (!strcmp(a, "--move")) {
                e->op = T2S_EDIT_MOVE;
                if ((rc = parse_xyz(argc, argv, &i, a, e->xyz))) return rc;
            } else if (!strcmp(a, "--rotate")) {
                e->op = T2S_EDIT_ROTATE;
                const char *v = i + 1 < argc ? argv[++i] : NULL;
                if (!parse_float(v, &e->yaw_deg))
                    return app_usage_error("edit", "--rotate %s: '%s' is not a finite number of degrees", e->id, v ? v : "(missing)");
            } else if (!strcmp(a, "--remove")) {
                e->op = T2S_EDIT_REMOVE;
            } else if (!strcmp(a, "--duplicate")) {
                e->op = T2S_EDIT_DUPLICATE;
                if ((rc = take(argc, argv, &i, a, "ID NEW_ID --at X Y Z", e->new_id, sizeof e->new_id))) return rc;
                if ((rc = expect(argc, argv, &i, "--duplicate ID NEW_ID", "--at"))) return rc;
                if ((rc = parse_xyz(argc, argv, &i, "--duplicate ... --at", e->xyz))) return rc;
            } else {
                e->op = T2S_EDIT_RESTYLE;
                if ((rc = expect(argc, argv, &i, "--restyle ID", "--text"))) return rc;
                const char *t = i + 1 < argc ? argv[++i] : NULL;
                if (!t || !*t) return app_usage_error("edit", "--restyle %s --text needs a non-empty text", e->id);
                if (strlen(t) >= sizeof e->text) return app_usage_error("edit", "--restyle %s: the text is too long", e->id);
                snprintf(e->text, sizeof e->text, "%s", t);
            }
        } else if (!strcmp(a, "--out") || !strcmp(a, "--clip")) {
            if (i + 1 >= argc) return app_usage_error("edit", "option '%s' needs a value", a);
            *(a[2] == 'o' ? &out : &clip) = argv[++i];
        } else if (!strcmp(a, "--refit-base")) {
            refit = 1;
        } else if (a[0] == '-' && a[1]) {
            return app_usage_error("edit", "unknown option '%s'", a);
        } else {
            if (run) return app_usage_error("edit", "unexpected argument '%s' (one RUN_DIR)", a);
            run = a;
        }
    }
    if (!run) return app_usage_error("edit", "expected a RUN_DIR (a finished stylize or edit run)");
    if (!n) return app_usage_error("edit", "no edits given (--move, --rotate, --remove, --duplicate, --restyle)");

    /* a bad run is one line before the device opens; CLIP only when something trains with it */
    t2s_edit_run_info info;
    t2s_status s = t2s_edit_check_run(run, &info);
    if (s != T2S_OK) return app_fail("edit", s);
    int restyles = 0;
    for (uint32_t k = 0; k < n; k++) restyles += edits[k].op == T2S_EDIT_RESTYLE;
    const char *clip_dir = clip ? clip : getenv("T2S_CLIP");
    if (restyles && (!clip_dir || !*clip_dir)) {
        fprintf(stderr, "text2scene edit: --restyle needs CLIP weights (--clip DIR or T2S_CLIP): the detail stage learns the "
                        "new text through CLIP, without it the text would change nothing; nothing was written\n");
        return EXIT_FAIL;
    }
    const int need_clip = restyles || (refit && info.clip);
    app_interrupt_install();
    app_progress progress;
    app_progress_init(&progress);
    t2s_shared shared = {.clip_dir = need_clip ? clip_dir : NULL, .clip_fp16 = info.clip_fp16, .progress = app_progress_cb,
                         .progress_user = &progress, .interrupted = app_interrupt_flag()};
    if (need_clip && (!clip_dir || !*clip_dir)) {
        fprintf(stderr, "text2scene edit: --refit-base: %s was made with CLIP; its base stage needs the same weights "
                        "(--clip DIR or T2S_CLIP)\n", run);
        return EXIT_FAIL;
    }
    if (!need_clip) shared.clip_dir = ""; /* says nothing: no edit here learns from text */
    if ((s = need_clip ? app_open_shared(&shared) : gpu_create(NULL, &shared.gpu)) != T2S_OK) return app_fail("edit", s);
    t2s_edit_job job = {.run_dir = run, .out_dir = out, .edits = edits, .n_edits = n, .refit_base = refit};
    t2s_job_result result;
    char written[1024];
    s = t2s_edit_run(&shared, &job, &result, written, sizeof written);
    app_progress_done(&progress);
    int closed = app_close_shared(&shared);
    if (s != T2S_OK) return app_fail("edit", s);
    if (closed != EXIT_OK) return closed;
    fprintf(stderr, "text2scene edit: %u edit(s) in %.1f s (base %.1f, detail %.1f, output %.1f); L_hist %.4f -> %.4f\n", n,
            result.seconds, result.stage_seconds[T2S_STAGE_I_BASE], result.stage_seconds[T2S_STAGE_I_DETAIL],
            result.stage_seconds[T2S_STAGE_I_OUTPUT], result.hist_before,
            result.hist_after);
    printf("%s/report.html\n", written);
    return EXIT_OK;
}
