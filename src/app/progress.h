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

/* SIGINT sets the flag (the pipeline stops after writing a checkpoint); a second SIGINT exits. */
void app_interrupt_install(void);
volatile sig_atomic_t *app_interrupt_flag(void);

/* Create the device and load CLIP from shared->clip_dir (NULL: colour-guided only, said once on
 * stderr). */
t2s_status app_open_shared(t2s_shared *shared);
/* Returns EXIT_FAIL when the validation layer reported anything (T2S_VALIDATE=1). */
int app_close_shared(t2s_shared *shared);

#endif
