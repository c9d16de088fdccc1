/* See alloc_fail.h. */
#include "alloc_fail.h"

#include <pthread.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <cmocka.h>

void *__real_malloc(size_t size);
void *__real_calloc(size_t n, size_t size);
void *__real_realloc(void *p, size_t size);
void __real_free(void *p);

enum { SET_SIZE = 1 << 20 };
#define TOMBSTONE ((void *)1)
static void *live[SET_SIZE];       /* blocks handed out while armed (open addressing) */
static long n_live;
static int armed;                  /* counting and tracking on */
static long fail_at;               /* the allocation (1-based) that fails; 0: none */
static long n_allocs;              /* allocations asked for since armed */
static int injected;               /* the failure happened in this run */
static pthread_mutex_t lock = PTHREAD_MUTEX_INITIALIZER;

static size_t slot_of(const void *p) { return (size_t)(((uintptr_t)p >> 4) * 0x9E3779B97F4A7C15ull >> 44) & (SET_SIZE - 1); }

static void track(void *p)
{
    size_t h = slot_of(p);
    while (live[h] && live[h] != TOMBSTONE) h = (h + 1) & (SET_SIZE - 1);
    live[h] = p;
    n_live++;
}

/* 1 when p was tracked (and is no more) */
static int untrack(void *p)
{
    for (size_t h = slot_of(p), n = 0; live[h] && n < SET_SIZE; h = (h + 1) & (SET_SIZE - 1), n++)
        if (live[h] == p) {
            live[h] = TOMBSTONE;
            n_live--;
            return 1;
        }
    return 0;
}

/* 1 when this allocation is the one to fail */
static int next_fails(void)
{
    if (!armed) return 0;
    if (++n_allocs == fail_at) {
        injected = 1;
        return 1;
    }
    return 0;
}

void *__wrap_malloc(size_t size)
{
    pthread_mutex_lock(&lock);
    void *p = next_fails() ? NULL : __real_malloc(size);
    if (p && armed) track(p);
    pthread_mutex_unlock(&lock);
    return p;
}

void *__wrap_calloc(size_t n, size_t size)
{
    pthread_mutex_lock(&lock);
    void *p = next_fails() ? NULL : __real_calloc(n, size);
    if (p && armed) track(p);
    pthread_mutex_unlock(&lock);
    return p;
}

void *__wrap_realloc(void *old, size_t size)
{
    pthread_mutex_lock(&lock);
    void *p = NULL;
    if (!next_fails()) {
        const int was = old && untrack(old);
        p = __real_realloc(old, size);
        if (p && (armed || was)) track(p);
        else if (!p && was) track(old); /* a failed realloc leaves the block with its owner */
    }
    pthread_mutex_unlock(&lock);
    return p;
}

void __wrap_free(void *p)
{
    if (!p) return;
    pthread_mutex_lock(&lock);
    untrack(p);
    __real_free(p);
    pthread_mutex_unlock(&lock);
}

char *__wrap_strdup(const char *s)
{
    const size_t n = strlen(s) + 1;
    char *d = __wrap_malloc(n);
    if (d) memcpy(d, s, n);
    return d;
}

static void arm(long k)
{
    pthread_mutex_lock(&lock);
    memset(live, 0, sizeof live);
    n_live = 0;
    n_allocs = 0;
    injected = 0;
    fail_at = k;
    armed = 1;
    pthread_mutex_unlock(&lock);
}

static void disarm(void)
{
    pthread_mutex_lock(&lock);
    armed = 0;
    pthread_mutex_unlock(&lock);
}

char ta_dir[512];

const char *ta_path(const char *name)
{
    static char p[4][700];
    static int k;
    k = (k + 1) % 4;
    snprintf(p[k], sizeof p[k], "%s/%s", ta_dir, name);
    return p[k];
}

void ta_sweep(const char *name, ta_entry_fn run)
{
    uint64_t want = 0, got;
    arm(0);
    t2s_status s = run(&want);
    const long total = n_allocs, leaked_clean = n_live;
    disarm();
    if (s != T2S_OK) fail_msg("%s: fails without injected failures: %s", name, t2s_last_error());
    if (leaked_clean) fail_msg("%s: %ld blocks still held after a clean run", name, leaked_clean);
    assert_true(total > 0); /* the wrappers see the project's allocations */
    long runs = 0, errors = 0, nomem = 0, absorbed = 0;
    for (long k = 1;; k += k < 400 ? 1 : k / 64) {
        t2s_clear_error();
        got = 0;
        arm(k);
        s = run(&got);
        const long held = n_live;
        const int hit = injected;
        disarm();
        if (!hit) { /* k past the last allocation of this run: done */
            if (s != T2S_OK || got != want) fail_msg("%s: a run without failure (k = %ld) differs", name, k);
            break;
        }
        runs++;
        if (held) fail_msg("%s: allocation %ld of %ld failed: %ld blocks leaked (status %d, \"%s\")", name, k, total, held,
                           (int)s, t2s_last_error());
        if (s == T2S_OK) {
            if (got != want) fail_msg("%s: allocation %ld of %ld failed, the call said OK but its result differs", name, k, total);
            absorbed++;
        } else {
            const char *e = t2s_last_error();
            if (!e || !*e) fail_msg("%s: allocation %ld of %ld failed: status %d without a message", name, k, total, (int)s);
            if (strchr(e, '\n')) fail_msg("%s: allocation %ld: the message is not one line: %s", name, k, e);
            errors++;
            nomem += strstr(e, "out of memory") != NULL;
        }
    }
    printf("%-15s %5ld allocations, %4ld runs with one failing: %4ld errors (%ld say \"out of memory\"), %ld absorbed\n",
           name, total, runs, errors, nomem, absorbed);
}

