#include "core/status.h"

#include <stdarg.h>
#include <stdio.h>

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
