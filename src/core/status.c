#include "core/status.h"

#include <stdarg.h>
#include <stdio.h>
#include <string.h>

static _Thread_local char last_error[1024];

t2s_status t2s_fail(t2s_status s, const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(last_error, sizeof last_error, fmt, ap);
    va_end(ap);
    return s;
}

const char *t2s_last_error(void) { return last_error; }
void t2s_clear_error(void) { last_error[0] = 0; }

t2s_status t2s_fail_nomem(const char *call, const char *file, int line)
{
    /* __FILE__ is the compiler's path; from src/ on is what a reader can look up */
    const char *rel = strstr(file, "src/");
    for (const char *p = rel; p && (p = strstr(p + 1, "/src/")) != NULL;) rel = p + 1;
    return t2s_fail(T2S_E_NOMEM, "out of memory: %s (%s:%d)", call, rel ? rel : file, line);
}
