#include "core/json_alloc.h"

#include <pthread.h>
#include <stdlib.h>

#include <cjson/cJSON.h>

static _Thread_local unsigned long failures;

static void *counting_malloc(size_t size)
{
    void *p = malloc(size);
    if (!p) failures++;
    return p;
}

static void install(void)
{
    cJSON_Hooks hooks = {.malloc_fn = counting_malloc, .free_fn = free};
    cJSON_InitHooks(&hooks);
}

unsigned long t2s_json_mark(void)
{
    static pthread_once_t once = PTHREAD_ONCE_INIT;
    pthread_once(&once, install);
    return failures;
}

t2s_status t2s_json_check_at(unsigned long mark, const char *what, const char *file, int line)
{
    return failures == mark ? T2S_OK : t2s_fail_nomem(what, file, line);
}

cJSON *t2s_json_append(cJSON *array, cJSON *item)
{
    if (array && item && cJSON_AddItemToArray(array, item)) return item;
    cJSON_Delete(item);
    return NULL;
}

cJSON *t2s_json_set(cJSON *object, const char *key, cJSON *item)
{
    if (object && item && cJSON_AddItemToObject(object, key, item)) return item;
    cJSON_Delete(item);
    return NULL;
}
