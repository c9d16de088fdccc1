#include "core/log.h"

#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static int current_level = -1;

static t2s_log_level level_from_env(void)
{
    const char *e = getenv("T2S_LOG");
    if (!e) return T2S_LOG_WARN;
    if (!strcmp(e, "error")) return T2S_LOG_ERROR;
    if (!strcmp(e, "info")) return T2S_LOG_INFO;
    if (!strcmp(e, "debug")) return T2S_LOG_DEBUG;
    return T2S_LOG_WARN;
}

void t2s_log_set_level(t2s_log_level level) { current_level = (int)level; }

t2s_log_level t2s_log_get_level(void)
{
    if (current_level < 0) current_level = (int)level_from_env();
    return (t2s_log_level)current_level;
}

void t2s_log(t2s_log_level level, const char *fmt, ...)
{
    static const char *tags[] = {"error", "warning", "info", "debug"};
    if (level > t2s_log_get_level()) return;
    char line[2048];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(line, sizeof line, fmt, ap);
    va_end(ap);
    fprintf(stderr, "text2scene: %s: %s\n", tags[level], line);
}
