/* Status codes and the last-error message.
 * Nothing below src/app prints to stdout or exits: functions return a t2s_status and record
 * one human-readable line (naming the file and the problem) with t2s_fail(); the app prints it. */
#ifndef T2S_CORE_STATUS_H
#define T2S_CORE_STATUS_H

typedef enum t2s_status {
    T2S_OK = 0,
    T2S_E_INPUT,       /* bad input: missing/corrupt file, bad values, wrong shapes */
    T2S_E_RUNTIME,     /* device, Vulkan, out of memory, I/O failure while writing */
    T2S_E_USAGE,       /* bad arguments to an API call or command */
    T2S_E_INTERRUPTED, /* the user asked to stop (Ctrl-C) */
    T2S_E_BUSY,        /* the output folder is held by another live run (core/runlock.h) */
    T2S_E_NOMEM = T2S_E_RUNTIME /* out of memory: a runtime failure (exit 1), see the policy below */
} t2s_status;

/* Record a one-line error message (printf format) and return s. Thread-local. */
t2s_status t2s_fail(t2s_status s, const char *fmt, ...) __attribute__((format(printf, 2, 3)));
/* The most recent message recorded on this thread ("" if none). */
const char *t2s_last_error(void);
void t2s_clear_error(void);

/* Out of memory, one policy everywhere: every allocation is checked (malloc, calloc, realloc,
 * strdup, and cJSON's builders through core/json_alloc.h); a failed one is a T2S_E_NOMEM status
 * whose message names the call and its file:line, returned like any other error after the
 * function has freed what it holds. Nothing aborts, nothing goes on with a NULL.
 * tests/test_host_io_alloc_failures.c fails the k-th allocation of host entry points for many k. */
t2s_status t2s_fail_nomem(const char *call, const char *file, int line);
/* The failure for an allocation `call` (its source text) that returned NULL here. */
#define T2S_NOMEM(call) t2s_fail_nomem((call), __FILE__, __LINE__)
/* ptr = expr; when that is NULL, return the T2S_E_NOMEM failure naming expr, file and line. */
#define T2S_ALLOC_OR_FAIL(ptr, expr) \
    do { if (((ptr) = (expr)) == NULL) return t2s_fail_nomem(#expr, __FILE__, __LINE__); } while (0)

/* Propagate a failing status. */
#define T2S_TRY(expr) do { t2s_status t2s_try_s_ = (expr); if (t2s_try_s_ != T2S_OK) return t2s_try_s_; } while (0)

#endif
