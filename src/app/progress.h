/* Progress lines for long stages (redrawn in place on a TTY, one line every few seconds
 * otherwise), Ctrl-C handling, and opening what stylize/batch share (device, CLIP). */
#ifndef T2S_APP_PROGRESS_H
#define T2S_APP_PROGRESS_H

#include <signal.h>

#include "style/stylize.h"

typedef struct app_progress {
    int tty;
    double last_ms, stage_start_ms;
    char stage[64], item[64];
    int drawn; /* a TTY line is on screen */
} app_progress;

void app_progress_init(app_progress *p);
void app_progress_cb(void *user, const char *stage, const char *item, int iter, int total, double loss);
void app_progress_done(app_progress *p);
/* The one warning for a text CLIP's context cuts (t2s_clip_cut_fn; user unused): it names the
 * text and how many of its tokens are used, on a line of its own below a progress bar. */
void app_warn_clip_cut(void *user, const char *text, int tokens, int kept);

/* SIGTERM and SIGINT set the flag to the signal (the job writes a checkpoint at its next unit
 * of work and returns T2S_E_INTERRUPTED); a job that has not stopped 7 s later is stopped with
 * its last checkpoint (t2s_stylize_abandon), the resume line printed, exit 128 + signal; a
 * second signal exits at once. SIGXFSZ is ignored (a file-size limit is a write error). */
void app_interrupt_install(void);
volatile sig_atomic_t *app_interrupt_flag(void);
/* 128 + the stop signal (143 SIGTERM, 130 SIGINT); EXIT_FAIL when none came. */
int app_interrupt_exit_code(void);
/* The command that continues this run: program and args as given, with --resume. */
void app_interrupt_set_resume(const char *program, int argc, char **argv);
/* "text2scene: to resume, run: ..." on stderr (nothing when no command was set). */
void app_interrupt_print_resume(void);

/* Create the device and load CLIP from shared->clip_dir (NULL: colour-guided only, said once on
 * stderr). */
t2s_status app_open_shared(t2s_shared *shared);
/* The preset of a run without --preset (t2s_settings_default_preset: best on a GPU device, fast on
 * a CPU device) by gpu's profile, or by a device opened for the question when gpu is NULL.
 * say: print the one line that says which applied and why (cmd: "stylize", "batch"). */
t2s_status app_default_preset(gpu_ctx *gpu, const char *cmd, int say, const char **out);
/* That line for gpu's device, once the caller knows the default applied (no preset key in a config). */
void app_say_default_preset(gpu_ctx *gpu, const char *cmd, const char *preset);
/* Returns EXIT_FAIL when the validation layer reported anything (T2S_VALIDATE=1). */
int app_close_shared(t2s_shared *shared);

#endif
