/* cJSON's allocations under the out-of-memory policy (core/status.h). cJSON's builders
 * (cJSON_Create*, cJSON_Add*ToObject, cJSON_AddItemTo*) report a failed allocation only by a
 * NULL or false that a writer would have to test after every call, and cJSON_Parse by the same
 * NULL as a syntax error. So cJSON allocates through a hook that counts failures per thread: a
 * writer takes a mark before building a tree and checks it once before using the tree. */
#ifndef T2S_CORE_JSON_ALLOC_H
#define T2S_CORE_JSON_ALLOC_H

#include "core/status.h"

/* Installs the hook (once per process) and returns this thread's count of failed cJSON
 * allocations so far. */
unsigned long t2s_json_mark(void);
/* T2S_OK when no cJSON allocation on this thread failed since mark; else the T2S_E_NOMEM
 * failure naming what (the tree being built) and file:line. */
t2s_status t2s_json_check_at(unsigned long mark, const char *what, const char *file, int line);
#define t2s_json_check(mark, what) t2s_json_check_at((mark), (what), __FILE__, __LINE__)

/* cJSON_AddItemToArray / cJSON_AddItemToObject that never leak: when the parent or the item is
 * NULL (an allocation failed; the mark counted it) the item is deleted. Returns the item when it
 * was added, else NULL (which later cJSON_Add* calls on it accept). */
struct cJSON;
struct cJSON *t2s_json_append(struct cJSON *array, struct cJSON *item);
struct cJSON *t2s_json_set(struct cJSON *object, const char *key, struct cJSON *item);

#endif
