/* Fault points: where the kill tests stop a run (docs/stylize.md, "Resume and interruption"). */
#ifndef T2S_STYLE_JOB_FAULT_H
#define T2S_STYLE_JOB_FAULT_H

/* T2S_FAULT=<point>:<n> kills the process with SIGKILL here when n matches, as a crash or
 * kill -9 would. */
void stz_fault_point(const char *point, int n);
/* Counted fault points: T2S_FAULT=<point>#<k> kills the process the k-th time it passes here
 * ("ckpt_write#3": in the middle of writing the third checkpoint; "output#2": when the second
 * output file is begun; "publish#1": after the first output was renamed into place). */
void stz_fault_count(const char *point);

#endif
