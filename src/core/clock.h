/* The one monotonic clock (CLOCK_MONOTONIC) for durations: progress, run logs, stage seconds,
 * benchmarks. Never for anything that enters an output file. */
#ifndef T2S_CORE_CLOCK_H
#define T2S_CORE_CLOCK_H

/* Milliseconds since an arbitrary fixed point (differences only). */
double t2s_now_ms(void);
/* The same clock in seconds. */
double t2s_now_s(void);

#endif
