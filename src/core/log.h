/* Diagnostics to stderr (never stdout). Level from T2S_LOG=error|warn|info|debug (default warn,
 * or info when the app asks for it with --verbose). */
#ifndef T2S_CORE_LOG_H
#define T2S_CORE_LOG_H

typedef enum { T2S_LOG_ERROR = 0, T2S_LOG_WARN, T2S_LOG_INFO, T2S_LOG_DEBUG } t2s_log_level;

void t2s_log_set_level(t2s_log_level level);
t2s_log_level t2s_log_get_level(void);
void t2s_log(t2s_log_level level, const char *fmt, ...) __attribute__((format(printf, 2, 3)));

#define T2S_WARN(...) t2s_log(T2S_LOG_WARN, __VA_ARGS__)
#define T2S_INFO(...) t2s_log(T2S_LOG_INFO, __VA_ARGS__)
#define T2S_DEBUG(...) t2s_log(T2S_LOG_DEBUG, __VA_ARGS__)

#endif
