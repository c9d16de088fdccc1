#define _POSIX_C_SOURCE 200809L
#include "app/progress.h"

#include <stdio.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

#include "app/app.h"
#include "app/clip_locate.h"
#include "nn/clip_gpu.h"
#include "style/clip_guide.h"

static double now_ms(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return ts.tv_sec * 1e3 + ts.tv_nsec / 1e6;
}

void app_progress_init(app_progress *p)
{
    memset(p, 0, sizeof *p);
    p->tty = isatty(STDERR_FILENO);
}

void app_progress_cb(void *user, const char *stage, const char *item, int iter, int total, double loss)
{
    app_progress *p = user;
    double t = now_ms();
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

static volatile sig_atomic_t interrupted;

static void on_sigint(int sig)
{
    if (interrupted) _exit(130); /* second Ctrl-C: stop now */
    interrupted = 1;
    static const char msg[] = "\ntext2scene: stopping after the next checkpoint (Ctrl-C again to quit now)\n";
    ssize_t r = write(STDERR_FILENO, msg, sizeof msg - 1);
    (void)r;
}

void app_interrupt_install(void)
{
    struct sigaction sa;
    memset(&sa, 0, sizeof sa);
    sa.sa_handler = on_sigint;
    sigemptyset(&sa.sa_mask);
    sigaction(SIGINT, &sa, NULL);
    sigaction(SIGTERM, &sa, NULL);
}

volatile sig_atomic_t *app_interrupt_flag(void) { return &interrupted; }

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
    }
    return s;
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
