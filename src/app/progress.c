#define _POSIX_C_SOURCE 200809L
#include "app/progress.h"

#include <stdio.h>
#include <string.h>
#include <time.h>
#include <unistd.h>
#include <pthread.h>
#include <semaphore.h>
#include <signal.h>
#include <stdlib.h>

#include "app/app.h"
#include "app/clip_locate.h"
#include "core/clock.h"
#include "nn/clip_gpu.h"
#include "style/loss/clip_guide.h"

/* The progress whose TTY line a warning must not overwrite: the command's, which lives as long
 * as the command runs (batch reuses one for all its jobs). */
static app_progress *drawing;

void app_progress_init(app_progress *p)
{
    memset(p, 0, sizeof *p);
    p->tty = isatty(STDERR_FILENO);
    drawing = p;
}

void app_warn_clip_cut(void *user, const char *text, int tokens, int kept)
{
    (void)user;
    if (drawing && drawing->drawn) fputc('\n', stderr), drawing->drawn = 0;
    int shown = (int)strlen(text);
    if (shown > 80) {
        shown = 80;
        while (shown > 0 && ((unsigned char)text[shown] & 0xC0) == 0x80) shown--; /* whole characters */
    }
    fprintf(stderr, "text2scene: warning: CLIP reads %d tokens; the text \"%.*s%s\" has %d: only its first %d tokens are used\n",
            kept, shown, text, text[shown] ? "..." : "", tokens, kept);
}

/* The guide's prompts (every object's, and each view's) embed the same style text, so one long
 * style text would warn once per prompt: a run says it once. */
static void warn_clip_cut_once(void *user, const char *text, int tokens, int kept)
{
    static int said;
    if (!said++) app_warn_clip_cut(user, text, tokens, kept);
}

void app_progress_cb(void *user, const char *stage, const char *item, int iter, int total, double loss)
{
    app_progress *p = user;
    double t = t2s_now_ms();
    int new_stage = strcmp(p->stage, stage) || strcmp(p->item, item ? item : "");
    if (new_stage) {
        if (p->drawn) fputc('\n', stderr), p->drawn = 0;
        snprintf(p->stage, sizeof p->stage, "%s", stage);
        snprintf(p->item, sizeof p->item, "%s", item ? item : "");
        p->stage_start_ms = t;
        p->last_ms = 0;
    }
    int last = iter >= total;
    if (!p->tty && !new_stage && !last && t - p->last_ms < 5000) return; /* logs: every 5 s */
    if (p->tty && !last && t - p->last_ms < 100) return;                  /* TTY: 10 redraws/s */
    p->last_ms = t;
    double el = (t - p->stage_start_ms) / 1e3;
    double rate = el > 0 ? iter / el : 0;
    double eta = rate > 0 ? (total - iter) / rate : 0;
    fprintf(stderr, "%s%-9s %-14.14s %5d/%-5d loss %9.5f  %6.2f it/s  ETA %5.0f s%s", p->tty ? "\r" : "", stage,
            item ? item : "", iter, total, loss, rate, eta, p->tty ? "\033[K" : "\n");
    p->drawn = p->tty;
    if (p->tty && last) fputc('\n', stderr), p->drawn = 0;
    fflush(stderr);
}

void app_progress_done(app_progress *p)
{
    if (p->drawn) fputc('\n', stderr);
    p->drawn = 0;
}

/* Stopping. The first SIGTERM or SIGINT sets the flag the job polls after every unit of work
 * (it then writes a checkpoint and returns T2S_E_INTERRUPTED), and wakes the deadline thread:
 * when the job has not returned STOP_GRACE_S later (one unit of work can take longer, e.g. a
 * structure candidate with CLIP at the paper preset), that thread waits for a checkpoint being
 * written, removes the job's temporaries and lock (t2s_stylize_abandon) and exits, so a
 * preempted job (Slurm, Kubernetes: SIGKILL 30 s after SIGTERM) is always gone within 10 s with
 * its last checkpoint whole. A second signal exits at once. */
#define STOP_GRACE_S 7.0

static volatile sig_atomic_t interrupted; /* the first stop signal, 0 before */
static sem_t stop_wakeup;
static char resume_line[8192]; /* "text2scene: to resume, run: ...\n", or "" */
static size_t resume_len;

static void say(const char *msg, size_t n)
{
    ssize_t r = write(STDERR_FILENO, msg, n);
    (void)r;
}

static void on_stop(int sig)
{
    if (interrupted) _exit(128 + sig); /* the second signal: stop now */
    interrupted = sig;
    static const char term[] = "\ntext2scene: SIGTERM: writing a checkpoint and stopping (a second signal stops at once)\n";
    static const char intr[] = "\ntext2scene: SIGINT: writing a checkpoint and stopping (Ctrl-C again stops at once)\n";
    if (sig == SIGTERM) say(term, sizeof term - 1);
    else say(intr, sizeof intr - 1);
    sem_post(&stop_wakeup); /* async-signal-safe */
}

static double grace_seconds(void)
{
    const char *e = getenv("T2S_STOP_GRACE_S"); /* tests make the deadline path quick to reach */
    char *end;
    double v = e && *e ? strtod(e, &end) : STOP_GRACE_S;
    return e && *e && (*end || !(v >= 0 && v <= STOP_GRACE_S)) ? STOP_GRACE_S : v;
}

static void *stop_deadline(void *unused)
{
    (void)unused;
    while (sem_wait(&stop_wakeup) != 0) {}
    double g = grace_seconds();
    struct timespec ts = {(time_t)g, (long)((g - (double)(time_t)g) * 1e9)};
    while (nanosleep(&ts, &ts) != 0) {}
    t2s_stylize_abandon();
    static const char msg[] = "text2scene: no checkpoint point reached in time; stopping with the last checkpoint\n";
    say(msg, sizeof msg - 1);
    if (resume_len) say(resume_line, resume_len);
    _exit(128 + interrupted);
}

void app_interrupt_install(void)
{
    static int installed;
    if (installed) return;
    installed = 1;
    sem_init(&stop_wakeup, 0, 0);
    pthread_t t;
    pthread_attr_t at;
    pthread_attr_init(&at);
    pthread_attr_setdetachstate(&at, PTHREAD_CREATE_DETACHED);
    int started = pthread_create(&t, &at, stop_deadline, NULL) == 0;
    pthread_attr_destroy(&at);
    if (!started) fprintf(stderr, "text2scene: warning: no stop deadline thread; a stop waits for the next checkpoint\n");
    struct sigaction sa;
    memset(&sa, 0, sizeof sa);
    sa.sa_handler = on_stop;
    sigemptyset(&sa.sa_mask);
    sigaction(SIGINT, &sa, NULL);
    sigaction(SIGTERM, &sa, NULL);
    /* a file-size limit (RLIMIT_FSIZE) is then a write error naming the file, not a silent kill */
    signal(SIGXFSZ, SIG_IGN);
}

volatile sig_atomic_t *app_interrupt_flag(void) { return &interrupted; }

int app_interrupt_exit_code(void) { return interrupted ? 128 + interrupted : EXIT_FAIL; }

/* An argument as the shell reads it back: bare when it is made of safe characters only. */
static size_t put_quoted(char *out, size_t cap, size_t n, const char *a)
{
    int safe = *a != 0;
    for (const char *p = a; *p; p++)
        if (!strchr("abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789_-./=:,+@%", *p)) safe = 0;
    if (safe) return n + (size_t)snprintf(out + n, n < cap ? cap - n : 0, "%s", a);
    n += (size_t)snprintf(out + n, n < cap ? cap - n : 0, "'");
    for (const char *p = a; *p; p++)
        n += (size_t)snprintf(out + n, n < cap ? cap - n : 0, *p == '\'' ? "'\\''" : "%c", *p);
    return n + (size_t)snprintf(out + n, n < cap ? cap - n : 0, "'");
}

void app_interrupt_set_resume(const char *program, int argc, char **argv)
{
#ifndef T2S_SOURCE_DIR
    /* a bundle (tools/bundle.sh): the command to give is its launcher's (<bundle>/text2scene
     * beside bin/), which sets up the environment bin/text2scene runs in (loader, driver) */
    char exe[4096], launcher[4200];
    ssize_t len = readlink("/proc/self/exe", exe, sizeof exe - 1);
    char *slash = len > 0 ? (exe[len] = 0, strrchr(exe, '/')) : NULL;
    if (slash) *slash = 0, slash = strrchr(exe, '/');
    if (slash) {
        *slash = 0;
        snprintf(launcher, sizeof launcher, "%s/text2scene", exe);
        if (access(launcher, X_OK) == 0) program = launcher;
    }
#endif
    size_t n = (size_t)snprintf(resume_line, sizeof resume_line, "text2scene: to resume, run: ");
    n = put_quoted(resume_line, sizeof resume_line, n, program);
    int has_resume = 0;
    for (int i = 0; i < argc; i++) {
        n += (size_t)snprintf(resume_line + n, n < sizeof resume_line ? sizeof resume_line - n : 0, " ");
        n = put_quoted(resume_line, sizeof resume_line, n, argv[i]);
        has_resume |= !strcmp(argv[i], "--resume");
    }
    if (!has_resume) n += (size_t)snprintf(resume_line + n, n < sizeof resume_line ? sizeof resume_line - n : 0, " --resume");
    n += (size_t)snprintf(resume_line + n, n < sizeof resume_line ? sizeof resume_line - n : 0, "\n");
    if (n >= sizeof resume_line) { /* too long to print whole: say what to add instead */
        n = (size_t)snprintf(resume_line, sizeof resume_line, "text2scene: to resume, run the same command with --resume\n");
    }
    resume_len = n;
}

void app_interrupt_print_resume(void)
{
    if (resume_len) say(resume_line, resume_len);
}

/* The one line that says which preset applied and why. */
static void say_default_preset(const char *cmd, const char *preset, int cpu, const char *why)
{
    fprintf(stderr, "text2scene %s: preset %s, the default on a %s device (%s; --preset paper|fast|tiny|best chooses)\n",
            cmd, preset, cpu ? "CPU" : "GPU", why);
}

t2s_status app_default_preset(gpu_ctx *gpu, const char *cmd, int say, const char **out)
{
    /* a forced profile kind decides without a device, so --print-settings and the host tests load no
     * Vulkan driver */
    const char *kind = getenv("T2S_PROFILE_KIND");
    if (!gpu && kind && (!strcmp(kind, "cpu") || !strcmp(kind, "gpu"))) {
        int cpu = !strcmp(kind, "cpu");
        char why[64];
        snprintf(why, sizeof why, "T2S_PROFILE_KIND=%s", kind);
        *out = t2s_settings_default_preset(cpu);
        if (say) say_default_preset(cmd, *out, cpu, why);
        return T2S_OK;
    }
    gpu_ctx *own = NULL;
    if (!gpu) T2S_TRY(gpu_create(NULL, &own));
    const gpu_profile *p = gpu_get_profile(gpu ? gpu : own);
    *out = t2s_settings_default_preset(p->is_cpu);
    if (say) app_say_default_preset(gpu ? gpu : own, cmd, *out);
    gpu_destroy(own);
    return T2S_OK;
}

void app_say_default_preset(gpu_ctx *gpu, const char *cmd, const char *preset)
{
    const gpu_profile *p = gpu_get_profile(gpu);
    char why[300];
    snprintf(why, sizeof why, "%s%s", p->device_name, p->profile_forced ? ", T2S_PROFILE_KIND" : "");
    say_default_preset(cmd, preset, p->is_cpu, why);
}

t2s_status app_open_shared(t2s_shared *shared)
{
    T2S_TRY(gpu_create(NULL, &shared->gpu));
    if (!shared->clip_dir || !*shared->clip_dir) {
        app_clip_location loc;
        app_clip_locate(NULL, &loc);
        fprintf(stderr, "text2scene: no CLIP weights (--clip DIR, T2S_CLIP, or %s, where tools/get-clip.sh puts them): "
                        "text guidance is off: the stages run on the colour (histogram) terms, and the detail stage, "
                        "which learns from text, is skipped (setting detail.without_clip runs it anyway)\n",
                loc.default_dir[0] ? loc.default_dir : "~/.local/share/text2scene/clip-vit-base-patch32");
        return T2S_OK;
    }
    t2s_status s = t2s_clip_guide_open(shared->gpu, shared->clip_dir, shared->clip_fp16 || clip_gpu_fp16_default(),
                                        (t2s_clip_guide **)&shared->clip);
    if (s != T2S_OK) {
        gpu_destroy(shared->gpu);
        shared->gpu = NULL;
        return s;
    }
    shared->clip->on_cut = warn_clip_cut_once;
    return T2S_OK;
}

int app_close_shared(t2s_shared *shared)
{
    t2s_clip_guide_close(shared->clip);
    shared->clip = NULL;
    /* with T2S_VALIDATE=1 a validation message is a failure, also of an otherwise good run */
    uint32_t messages = shared->gpu ? gpu_validation_messages(shared->gpu) : 0;
    gpu_destroy(shared->gpu);
    shared->gpu = NULL;
    if (messages) fprintf(stderr, "text2scene: %u Vulkan validation message(s) (see above)\n", messages);
    return messages ? EXIT_FAIL : EXIT_OK;
}
