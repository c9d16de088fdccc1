/* Kills at any instant resume to the same bytes. A small scene (one wall, one chair) with the
 * tiny random CLIP model runs every stage (structure search with the CLIP term, part rounds,
 * base colours, detail, output; test_e2e_stylize covers kills in the detail stage's displacement). Against one uninterrupted run:
 *  - SIGKILL at random instants inside every stage (the instant drawn inside the stage's time
 *    in the uninterrupted run, after this run's log says the stage began; the log says where
 *    the kill landed), some with a checkpoint after every unit of work
 *    (T2S_CHECKPOINT_SECONDS=0), then --resume: scene.glb byte for byte the same every time;
 *  - SIGKILL in the middle of writing a checkpoint, while outputs are written and between the
 *    renames that publish them (fault points): no finished-looking file is left, the resume
 *    gives the same bytes;
 *  - SIGTERM at random instants inside the structure scan, the base and the detail stage (the
 *    stages with units of work): exit 143 within 10 s, the resume command on
 *    stderr, and running that command gives the same bytes; SIGTERM inside a unit of work
 *    longer than the stop deadline (T2S_STOP_GRACE_S) still stops in time with the last
 *    checkpoint whole;
 *  - a full disk (RLIMIT_FSIZE) and a read-only output folder: one clear line naming the file,
 *    exit 1, the checkpoint as it was, and the resume afterwards gives the same bytes;
 *  - a resume on another device (llvmpipe at 512 bits where the checkpoint was made at the
 *    default width, on a CPU with AVX-512): refused with exit 1 naming both devices, the
 *    checkpoint as it was, and the resume on the first device gives the same bytes.
 * Every run writes its own folder; the uninterrupted run is made by the group fixture. */
#define _GNU_SOURCE
#include <errno.h>
#include <fcntl.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/prctl.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include <linux/capability.h>

#include "core/clock.h"
#include "core/cpu.h"
#include "core/fs.h"
#include "testutil.h"

static const char *STAGES[5] = {"structure", "parts", "base", "detail", "output"};

static char tmp[512], scene[700], config[700], model[700], ref[700];
static const char *tool;
static double ref_begin[5], ref_end[5]; /* stage windows of the uninterrupted run (log times, s) */
static double ref_total;                /* its wall time, start to exit */
static int have_clip;

static void sleep_s(double s)
{
    if (s <= 0) return;
    struct timespec ts = {(time_t)s, (long)((s - (double)(time_t)s) * 1e9)};
    while (nanosleep(&ts, &ts) != 0 && errno == EINTR) {}
}

typedef struct run_opts {
    const char *fault;         /* T2S_FAULT, or NULL */
    const char *ckpt_seconds;  /* T2S_CHECKPOINT_SECONDS, or NULL */
    const char *grace;         /* T2S_STOP_GRACE_S, or NULL */
    long fsize_limit;          /* RLIMIT_FSIZE in bytes; 0: none */
    int no_dac_override;       /* drop CAP_DAC_OVERRIDE (root writes into a 0555 folder otherwise) */
    const char *vector_width;  /* LP_NATIVE_VECTOR_WIDTH, or NULL */
    int resume;
} run_opts;

/* Start the tool on the test scene with output folder out; stderr goes to out.err. */
static pid_t start(const char *out, const run_opts *o)
{
    char err_path[800];
    snprintf(err_path, sizeof err_path, "%s.err", out);
    pid_t pid = fork();
    if (pid < 0) fail_msg("fork: %s", strerror(errno));
    if (pid == 0) {
        int fd = open(err_path, O_WRONLY | O_CREAT | O_TRUNC, 0644);
        if (fd >= 0) dup2(fd, 2), close(fd);
        if (o->fault) setenv("T2S_FAULT", o->fault, 1);
        if (o->ckpt_seconds) setenv("T2S_CHECKPOINT_SECONDS", o->ckpt_seconds, 1);
        if (o->grace) setenv("T2S_STOP_GRACE_S", o->grace, 1);
        if (o->vector_width) setenv("LP_NATIVE_VECTOR_WIDTH", o->vector_width, 1);
        if (o->fsize_limit) {
            struct rlimit rl = {(rlim_t)o->fsize_limit, (rlim_t)o->fsize_limit};
            if (setrlimit(RLIMIT_FSIZE, &rl) != 0) _exit(120);
            signal(SIGXFSZ, SIG_IGN);
        }
        if (o->no_dac_override &&
            (prctl(PR_CAPBSET_DROP, CAP_DAC_OVERRIDE, 0, 0, 0) != 0 || prctl(PR_CAPBSET_DROP, CAP_DAC_READ_SEARCH, 0, 0, 0) != 0))
            _exit(121);
        const char *argv[24];
        int n = 0;
        argv[n++] = tool, argv[n++] = "stylize", argv[n++] = scene;
        argv[n++] = "--target", argv[n++] = T2S_SOURCE_DIR "/assets/demo/target.png";
        argv[n++] = "--style", argv[n++] = "mid-century", argv[n++] = "--preset", argv[n++] = "tiny";
        argv[n++] = "--config", argv[n++] = config;
        argv[n++] = "--clip", argv[n++] = model, argv[n++] = "--out", argv[n++] = out;
        if (o->resume) argv[n++] = "--resume";
        argv[n] = NULL;
        execv(tool, (char **)argv);
        _exit(127);
    }
    return pid;
}

/* Exit code as the shell reports it (128 + signal when killed). */
static int finish(pid_t pid)
{
    int st;
    while (waitpid(pid, &st, 0) < 0)
        if (errno != EINTR) fail_msg("waitpid: %s", strerror(errno));
    return WIFSIGNALED(st) ? 128 + WTERMSIG(st) : WEXITSTATUS(st);
}

static int run(const char *out, const run_opts *o) { return finish(start(out, o)); }

static void read_text(const char *path, char *buf, size_t size)
{
    buf[0] = 0;
    FILE *f = fopen(path, "rb");
    if (!f) return;
    size_t n = fread(buf, 1, size - 1, f);
    buf[n] = 0;
    fclose(f);
}

static void stderr_of(const char *out, char *buf, size_t size)
{
    char p[800];
    snprintf(p, sizeof p, "%s.err", out);
    read_text(p, buf, size);
}

/* The log of a run: the stage it was in last (begun, not ended; -1: none begun, 5: all ended),
 * and the begin/end times of each stage when asked. */
static int stage_in_log(const char *out, double *begin, double *end)
{
    char p[800];
    snprintf(p, sizeof p, "%s/log.jsonl", out);
    FILE *f = fopen(p, "rb");
    if (!f) return -1;
    char line[65536];
    int in = -1, ended = -1;
    while (fgets(line, sizeof line, f)) {
        int b = strstr(line, "\"event\":\"stage_begin\"") != NULL, e = strstr(line, "\"event\":\"stage_end\"") != NULL;
        if (!b && !e) continue;
        for (int i = 0; i < 5; i++) {
            char key[64];
            snprintf(key, sizeof key, "\"stage\":\"%s\"", STAGES[i]);
            if (!strstr(line, key)) continue;
            const char *t = strstr(line, "\"t\":");
            double tv = t ? atof(t + 4) : 0;
            if (b) in = i, begin ? begin[i] = tv : 0;
            if (e) ended = i, end ? end[i] = tv : 0;
        }
    }
    fclose(f);
    return ended == 4 ? 5 : in;
}

static int exists(const char *dir, const char *rel)
{
    char p[1000];
    struct stat st;
    snprintf(p, sizeof p, "%s/%s", dir, rel);
    return stat(p, &st) == 0;
}

static void assert_same_scene(const char *out, const char *what)
{
    char a[800], b[800], *x, *y;
    size_t nx, ny;
    snprintf(a, sizeof a, "%s/scene.glb", ref);
    snprintf(b, sizeof b, "%s/scene.glb", out);
    assert_int_equal(t2s_read_file(a, &x, &nx), T2S_OK);
    if (t2s_read_file(b, &y, &ny) != T2S_OK) fail_msg("%s: the resumed run has no scene.glb", what);
    if (nx != ny || memcmp(x, y, nx)) fail_msg("%s: resumed scene.glb differs from the uninterrupted run (%zu vs %zu bytes)", what, ny, nx);
    free(x), free(y);
}

/* Nothing that looks finished in a folder whose run did not finish. */
static void assert_not_finished(const char *out, const char *what)
{
    static const char *files[] = {"summary.json", "report.html", "scene.glb"};
    for (int i = 0; i < 3; i++)
        if (exists(out, files[i])) fail_msg("%s: %s left behind by a run that did not finish", what, files[i]);
}

static void resume_and_compare(const char *out, const char *what)
{
    run_opts o = {.resume = 1};
    int rc = run(out, &o);
    if (rc != 0) {
        char err[4096];
        stderr_of(out, err, sizeof err);
        fail_msg("%s: resume failed (%d): %s", what, rc, err);
    }
    assert_same_scene(out, what);
}

/* Start a run, wait until its log says `stage` began, then `delay` seconds more, and send sig.
 * Returns the exit code; *landed: the stage the log says it was in; *exit_s: signal to exit. */
static int signal_in_stage(const char *out, int stage, double delay, int sig, const run_opts *o, int *landed, double *exit_s)
{
    pid_t pid = start(out, o);
    double t0 = t2s_now_s();
    for (;;) {
        int st, w = waitpid(pid, &st, WNOHANG);
        if (w == pid) fail_msg("%s: the run ended before stage %s began (status %d)", out, STAGES[stage], st);
        int in = stage_in_log(out, NULL, NULL);
        if (in >= stage) break;
        if (t2s_now_s() - t0 > 600) { kill(pid, SIGKILL); fail_msg("%s: stage %s never began", out, STAGES[stage]); }
        sleep_s(0.002);
    }
    sleep_s(delay);
    kill(pid, sig);
    double ts = t2s_now_s();
    int rc = finish(pid);
    *exit_s = t2s_now_s() - ts;
    *landed = stage_in_log(out, NULL, NULL); /* the log is flushed at every event */
    return rc;
}

static int setup(void **state)
{
    (void)state;
    tool = tu_tool();
    if (!tool) return 0;
    tu_tmpdir(tmp, sizeof tmp);
    if (!tu_tiny_clip(tmp, model, sizeof model)) return 0;
    have_clip = 1;
    snprintf(scene, sizeof scene, "%s/small.json", tmp);
    char json[4096];
    snprintf(json, sizeof json,
             "{\"name\": \"small\", \"structure\": [{\"mesh\": \"%s/assets/demo/room.obj\", \"class\": \"wall\"}],\n"
             " \"objects\": [{\"id\": \"chair\", \"mesh\": \"%s/assets/demo/chair.obj\", \"class\": \"chair\"}]}\n",
             T2S_SOURCE_DIR, T2S_SOURCE_DIR);
    tu_write_text(scene, json);
    /* the tiny preset made smaller still: every stage runs a few units of work */
    snprintf(config, sizeof config, "%s/small_settings.json", tmp);
    tu_write_text(config, "{\"structure.candidates\": 4, \"base.iterations\": 6, \"base.size\": 32, \"detail.iterations\": 4,"
                          " \"detail.subdivide_faces\": 600, \"parts.iterations\": 4, \"checkpoint_every\": 3}\n");
    snprintf(ref, sizeof ref, "%s/uninterrupted", tmp);
    run_opts o = {0};
    double t0 = t2s_now_s();
    int rc = run(ref, &o);
    ref_total = t2s_now_s() - t0;
    if (rc != 0) {
        char err[4096];
        stderr_of(ref, err, sizeof err);
        fprintf(stderr, "the uninterrupted run failed (%d): %s\n", rc, err);
        return -1;
    }
    if (stage_in_log(ref, ref_begin, ref_end) != 5) { fprintf(stderr, "uninterrupted run: stages missing in its log\n"); return -1; }
    printf("uninterrupted run: %.1f s;", ref_total);
    for (int i = 0; i < 5; i++) printf(" %s %.2f s", STAGES[i], ref_end[i] - ref_begin[i]);
    printf("\n");
    return 0;
}

#define NEED_CLIP() do { if (!have_clip) { skip(); } } while (0)

/* SIGKILL at random instants inside every stage, then resume. */
static void test_sigkill_in_every_stage(void **state)
{
    (void)state;
    NEED_CLIP();
    t2s_rng r;
    t2s_rng_init(&r, t2s_rng_key(14, 1, 0));
    int hits[5] = {0};
    for (int k = 0; k < 5; k++) {
        const int stage = k;
        char out[700], what[160];
        snprintf(out, sizeof out, "%s/sigkill_%d", tmp, k);
        run_opts o = {.ckpt_seconds = k % 2 ? "0" : NULL}; /* half of them checkpoint after every unit */
        int landed = -2, tries = 0, rc;
        double exit_s;
        double len = ref_end[stage] - ref_begin[stage];
        do { /* a stage shorter in this run than in the uninterrupted one: a shorter delay */
            tu_rmtree(out);
            double delay = t2s_rng_uniform(&r) * len * (tries ? 0.2 : 0.8);
            rc = signal_in_stage(out, stage, delay, SIGKILL, &o, &landed, &exit_s);
            snprintf(what, sizeof what, "SIGKILL %d (%s, %.3f s in)", k, STAGES[stage], delay);
        } while (landed != stage && ++tries < 3);
        if (landed != stage) fail_msg("%s: the kill landed in stage %d, not %s, three times", what, landed, STAGES[stage]);
        assert_int_equal(rc, 128 + SIGKILL);
        hits[stage]++;
        assert_not_finished(out, what);
        resume_and_compare(out, what);
        printf("%s: resumed to the same scene.glb\n", what);
    }
    for (int i = 0; i < 5; i++) assert_true(hits[i] > 0);
}

/* SIGKILL while a checkpoint is half written, while outputs are written, and between the
 * renames that publish them. */
static void test_sigkill_while_writing(void **state)
{
    (void)state;
    NEED_CLIP();
    /* with a checkpoint after every unit of work there are dozens of checkpoints, and a run
     * writes about twenty outputs: every point below is passed (the kill is checked) */
    static const char *faults[] = {"ckpt_write#2", "output#4", "publish#5"};
    for (size_t k = 0; k < sizeof faults / sizeof faults[0]; k++) {
        char out[700], what[160];
        snprintf(out, sizeof out, "%s/fault_%zu", tmp, k);
        snprintf(what, sizeof what, "SIGKILL at %s", faults[k]);
        run_opts o = {.fault = faults[k], .ckpt_seconds = "0"};
        int rc = run(out, &o);
        if (rc != 128 + SIGKILL) fail_msg("%s: expected the run to be killed there, got exit %d", what, rc);
        assert_false(exists(out, "summary.json"));
        assert_not_finished(out, what); /* publish: the files that look finished are renamed last */
        if (!strncmp(faults[k], "ckpt_write", 10)) { /* the half-written one is a temporary beside it */
            char p[800], cmd[900];
            snprintf(p, sizeof p, "%s", out);
            snprintf(cmd, sizeof cmd, "ls %s | grep -q 'checkpoint.t2s.tmp'", p);
            if (system(cmd) != 0) fail_msg("%s: no half-written checkpoint temporary (did the kill land inside the write?)", what);
        }
        resume_and_compare(out, what);
        char cmd[900];
        snprintf(cmd, sizeof cmd, "find %s -name '*.tmp*' | grep -q .", out);
        if (system(cmd) == 0) fail_msg("%s: temporaries left after the resumed run finished", what);
        printf("%s: resumed to the same scene.glb\n", what);
    }
}

/* SIGTERM at random instants inside the stages with the longest units of work: exit 143 within
 * 10 s with the resume command, and that command gives the same bytes. */
static void test_sigterm_at_random_instants(void **state)
{
    (void)state;
    NEED_CLIP();
    t2s_rng r;
    t2s_rng_init(&r, t2s_rng_key(14, 2, 0));
    double worst = 0;
    static const int stages[3] = {0, 2, 3}; /* structure (its scan), base, detail */
    for (int si = 0; si < 3; si++) {
        const int stage = stages[si];
        char out[700], what[160], err[8192];
        snprintf(out, sizeof out, "%s/sigterm_%d", tmp, stage);
        run_opts o = {0};
        int landed, rc;
        double exit_s, delay = t2s_rng_uniform(&r) * (ref_end[stage] - ref_begin[stage]) * 0.5;
        rc = signal_in_stage(out, stage, delay, SIGTERM, &o, &landed, &exit_s);
        snprintf(what, sizeof what, "SIGTERM in %s (%.3f s in, landed in %s)", STAGES[stage], delay,
                 landed >= 0 && landed < 5 ? STAGES[landed] : "-");
        stderr_of(out, err, sizeof err);
        if (rc == 0) { printf("%s: the run had finished\n", what); continue; }
        if (rc != 143) fail_msg("%s: exit %d, expected 143: %s", what, rc, err);
        if (exit_s > 10) fail_msg("%s: took %.1f s to exit", what, exit_s);
        if (exit_s > worst) worst = exit_s;
        assert_not_finished(out, what);
        const char *line = strstr(err, "to resume, run: ");
        if (!line) fail_msg("%s: no resume line on stderr: %s", what, err);
        char cmd[4096];
        snprintf(cmd, sizeof cmd, "%.*s >/dev/null 2>%s.resume.err", (int)strcspn(line + 16, "\n"), line + 16, out);
        if (!strstr(cmd, "--resume")) fail_msg("%s: the resume command lacks --resume: %s", what, cmd);
        rc = system(cmd);
        if (rc != 0) fail_msg("%s: the printed resume command failed (%d): %s", what, rc, cmd);
        assert_same_scene(out, what);
        printf("%s: exit 143 after %.2f s, resumed to the same scene.glb\n", what, exit_s);
    }
    printf("longest SIGTERM-to-exit: %.2f s\n", worst);

    /* a unit of work that outlasts the stop deadline: the deadline thread stops the run in time
     * with the last checkpoint whole (the grace made short here instead of a slow unit) */
    char out[700], what[] = "SIGTERM with a 0 s deadline", err[8192];
    snprintf(out, sizeof out, "%s/sigterm_deadline", tmp);
    run_opts o = {.grace = "0"};
    int landed;
    double exit_s;
    int rc = signal_in_stage(out, 2, 0.3 * (ref_end[2] - ref_begin[2]), SIGTERM, &o, &landed, &exit_s);
    stderr_of(out, err, sizeof err);
    if (rc != 143) fail_msg("%s: exit %d: %s", what, rc, err);
    assert_not_finished(out, what);
    assert_non_null(strstr(err, "to resume, run: "));
    resume_and_compare(out, what);
}

/* Full disk and read-only output folder: one line naming the file, exit 1, checkpoint intact. */
static void test_full_disk_and_read_only(void **state)
{
    (void)state;
    NEED_CLIP();
    char out[700], err[8192], ck[800], *before, *after;
    size_t nb, na;
    snprintf(out, sizeof out, "%s/full", tmp);
    snprintf(ck, sizeof ck, "%s/checkpoint.t2s", out);
    run_opts kill_in_base = {.fault = "base:3"};
    assert_int_equal(run(out, &kill_in_base), 128 + SIGKILL);
    assert_int_equal(t2s_read_file(ck, &before, &nb), T2S_OK);

    /* a file-size limit below the checkpoint's size: its next write fails */
    run_opts full = {.fsize_limit = (long)nb / 2, .resume = 1};
    int rc = run(out, &full);
    stderr_of(out, err, sizeof err);
    if (rc != 1) fail_msg("full disk: exit %d, expected 1: %s", rc, err);
    if (!strstr(err, "checkpoint.t2s") || !strstr(err, "too large")) fail_msg("full disk: the error does not name the file and the cause: %s", err);
    assert_int_equal(t2s_read_file(ck, &after, &na), T2S_OK);
    if (na != nb || memcmp(before, after, nb)) fail_msg("full disk: the checkpoint changed");
    free(after);
    assert_not_finished(out, "full disk");
    printf("full disk: %s", strstr(err, "text2scene stylize:") ? strstr(err, "text2scene stylize:") : err);

    /* read-only folder (root: without CAP_DAC_OVERRIDE, else a 0555 folder does not stop it) */
    assert_int_equal(chmod(out, 0555), 0);
    run_opts ro = {.no_dac_override = geteuid() == 0, .resume = 1};
    rc = run(out, &ro);
    assert_int_equal(chmod(out, 0755), 0);
    stderr_of(out, err, sizeof err);
    if (rc == 121) {
        tu_skip_note(0, "cannot drop CAP_DAC_OVERRIDE: the read-only folder case did not run");
    } else {
        if (rc != 1) fail_msg("read-only folder: exit %d, expected 1: %s", rc, err);
        if (!strstr(err, out)) fail_msg("read-only folder: the error does not name a file in %s: %s", out, err);
        assert_int_equal(t2s_read_file(ck, &after, &na), T2S_OK);
        if (na != nb || memcmp(before, after, nb)) fail_msg("read-only folder: the checkpoint changed");
        free(after);
        printf("read-only folder: %s", strstr(err, "text2scene stylize:") ? strstr(err, "text2scene stylize:") : err);
    }
    free(before);

    /* space again: the resume finishes with the same bytes */
    resume_and_compare(out, "after the full disk and the read-only folder");
}

/* A checkpoint made at 256 bits, resumed at 512: refused, unchanged. */
static void test_resume_on_another_device(void **state)
{
    (void)state;
    NEED_CLIP();
    if (!t2s_cpu_get()->avx512f) {
        tu_skip_note(0, "the CPU has no AVX-512: llvmpipe has one vector width here");
        return;
    }
    char out[700], err[8192], ck[800], *before, *after;
    size_t nb, na;
    snprintf(out, sizeof out, "%s/other_device", tmp);
    snprintf(ck, sizeof ck, "%s/checkpoint.t2s", out);
    /* killed after the first unit of work: the refusal comes before any work, and the other cases
     * show that a resume at the same width gives the same bytes */
    run_opts kill_early = {.fault = "structure:1", .ckpt_seconds = "0", .vector_width = "256"};
    assert_int_equal(run(out, &kill_early), 128 + SIGKILL);
    assert_int_equal(t2s_read_file(ck, &before, &nb), T2S_OK);
    run_opts wide = {.vector_width = "512", .resume = 1};
    int rc = run(out, &wide);
    stderr_of(out, err, sizeof err);
    if (rc != 1) fail_msg("resume at 512 bits: exit %d, expected 1: %s", rc, err);
    if (!strstr(err, "checkpoint.t2s") || !strstr(err, "made on another device") || !strstr(err, "512 bits"))
        fail_msg("resume at 512 bits: the error does not name the file, the cause and the device: %s", err);
    assert_int_equal(t2s_read_file(ck, &after, &na), T2S_OK);
    if (na != nb || memcmp(before, after, nb)) fail_msg("resume at 512 bits: the checkpoint changed");
    free(before), free(after);
    assert_not_finished(out, "resume at 512 bits");
    printf("resume at 512 bits: %s", strstr(err, "text2scene stylize:") ? strstr(err, "text2scene stylize:") : err);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_sigkill_in_every_stage),
        cmocka_unit_test(test_sigkill_while_writing),
        cmocka_unit_test(test_sigterm_at_random_instants),
        cmocka_unit_test(test_full_disk_and_read_only),
        cmocka_unit_test(test_resume_on_another_device),
    };
    return tu_exit(tu_run_tests(tests, setup, NULL));
}
