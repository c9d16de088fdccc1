#define _POSIX_C_SOURCE 200809L
#include "core/runlock.h"

#include <errno.h>
#include <fcntl.h>
#include <math.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <time.h>
#include <unistd.h>

/* A takeover guard older than this was left by a worker that died between its two steps. */
#define TAKEOVER_GUARD_STALE_S 30.0

static void this_host(char *out, size_t size)
{
    if (gethostname(out, size) != 0) snprintf(out, size, "unknown");
    out[size - 1] = 0;
}

static double now_s(void)
{
    struct timespec t;
    clock_gettime(CLOCK_REALTIME, &t);
    return (double)t.tv_sec + t.tv_nsec * 1e-9;
}

static double file_age_s(const struct stat *st)
{
    return now_s() - ((double)st->st_mtim.tv_sec + st->st_mtim.tv_nsec * 1e-9);
}

double t2s_runlock_default_stale(void)
{
    const char *v = getenv("T2S_LOCK_STALE");
    char *end;
    double s = v ? strtod(v, &end) : 0;
    return v && *v && !*end && s > 0 && isfinite(s) ? s : T2S_LOCK_STALE_DEFAULT_S;
}

static int read_holder(const char *path, t2s_lock_holder *h)
{
    memset(h, 0, sizeof *h);
    struct stat st;
    if (stat(path, &st) != 0) return 0;
    h->heartbeat_age_s = file_age_s(&st);
    FILE *f = fopen(path, "r");
    if (!f) return errno == ENOENT ? 0 : 1;
    char line[512];
    int fields = 0;
    while (fgets(line, sizeof line, f)) {
        line[strcspn(line, "\n")] = 0;
        if (!strncmp(line, "host=", 5)) snprintf(h->host, sizeof h->host, "%.255s", line + 5), fields++;
        else if (!strncmp(line, "pid=", 4)) h->pid = strtol(line + 4, NULL, 10), fields++;
        else if (!strncmp(line, "started=", 8)) h->started = strtoll(line + 8, NULL, 10), fields++;
    }
    fclose(f);
    h->parsed = fields == 3 && h->pid > 0 && h->host[0];
    return 1;
}

int t2s_runlock_read(const char *dir, t2s_lock_holder *h)
{
    char path[1100];
    snprintf(path, sizeof path, "%s/run.lock", dir);
    return read_holder(path, h);
}

int t2s_runlock_is_stale(const t2s_lock_holder *h, double stale_after_s)
{
    if (stale_after_s <= 0) stale_after_s = t2s_runlock_default_stale();
    /* a live holder refreshes the file: an old heartbeat means it is gone (on this host too,
     * where the pid may since have been reused by an unrelated process) */
    if (h->heartbeat_age_s > stale_after_s) return 1;
    if (h->parsed) {
        char host[256];
        this_host(host, sizeof host);
        if (!strcmp(host, h->host)) /* the pid can be asked: EPERM means it exists (another user) */
            return kill((pid_t)h->pid, 0) != 0 && errno == ESRCH;
    }
    return 0; /* another host, or a half-written file, with a recent heartbeat */
}

static void *heartbeat_main(void *arg)
{
    t2s_runlock *l = arg;
    pthread_mutex_lock(&l->mu);
    while (!l->stop) {
        struct timespec until;
        clock_gettime(CLOCK_REALTIME, &until);
        double t = until.tv_sec + until.tv_nsec * 1e-9 + l->heartbeat_s;
        until.tv_sec = (time_t)t;
        until.tv_nsec = (long)((t - (double)until.tv_sec) * 1e9);
        if (pthread_cond_timedwait(&l->cv, &l->mu, &until) == ETIMEDOUT && !l->stop)
            utimensat(AT_FDCWD, l->path, NULL, 0); /* a failed touch only makes the lock look older */
    }
    pthread_mutex_unlock(&l->mu);
    return NULL;
}

/* One O_EXCL attempt: 1 when created (and written), 0 when it exists, -1 on another error. */
static int try_create(const char *path)
{
    int fd = open(path, O_WRONLY | O_CREAT | O_EXCL, 0644);
    if (fd < 0) return errno == EEXIST ? 0 : -1;
    char host[256], text[512];
    this_host(host, sizeof host);
    int n = snprintf(text, sizeof text, "host=%s\npid=%ld\nstarted=%lld\n", host, (long)getpid(), (long long)time(NULL));
    int ok = write(fd, text, (size_t)n) == n;
    ok = fsync(fd) == 0 && ok;
    ok = close(fd) == 0 && ok;
    if (!ok) { unlink(path); return -1; }
    return 1;
}

static t2s_status busy(const char *path, const t2s_lock_holder *h)
{
    if (!h->parsed)
        return t2s_fail(T2S_E_BUSY, "%s: the folder is locked by another run (lock being written, refreshed %.0f s ago)",
                        path, h->heartbeat_age_s);
    return t2s_fail(T2S_E_BUSY, "%s: the folder is in use by a live run (host %s, pid %ld, started %.0f s ago); "
                    "not starting a second one", path, h->host, h->pid, difftime(time(NULL), (time_t)h->started));
}

/* The lock exists and was judged stale: replace it under the takeover guard, after checking
 * that it is still the same stale lock (another worker may have taken it over meanwhile). */
static int take_over(const char *path, const t2s_lock_holder *seen, double stale_after_s)
{
    char guard[1200];
    snprintf(guard, sizeof guard, "%s.takeover", path);
    int fd = open(guard, O_WRONLY | O_CREAT | O_EXCL, 0644);
    if (fd < 0) {
        struct stat st;
        if (errno != EEXIST || stat(guard, &st) != 0 || file_age_s(&st) < TAKEOVER_GUARD_STALE_S) return 0;
        unlink(guard); /* left by a worker that died mid-takeover */
        if ((fd = open(guard, O_WRONLY | O_CREAT | O_EXCL, 0644)) < 0) return 0;
    }
    close(fd);
    t2s_lock_holder now;
    int got = 0;
    if (!read_holder(path, &now)) got = try_create(path); /* released meanwhile */
    else if (now.parsed == seen->parsed && now.pid == seen->pid && now.started == seen->started &&
             !strcmp(now.host, seen->host) && t2s_runlock_is_stale(&now, stale_after_s)) {
        unlink(path);
        got = try_create(path);
    }
    unlink(guard);
    return got;
}

t2s_status t2s_runlock_acquire(t2s_runlock *l, const char *dir, double stale_after_s, int *took_over,
                               t2s_lock_holder *took_from)
{
    memset(l, 0, sizeof *l);
    if (took_over) *took_over = 0;
    if (stale_after_s <= 0) stale_after_s = t2s_runlock_default_stale();
    snprintf(l->path, sizeof l->path, "%s/run.lock", dir);
    int r = try_create(l->path);
    if (r < 0) return t2s_fail(T2S_E_RUNTIME, "%s: cannot create the lock file: %s", l->path, strerror(errno));
    if (r == 0) {
        t2s_lock_holder h;
        if (!read_holder(l->path, &h)) r = try_create(l->path); /* released between the two calls */
        else if (!t2s_runlock_is_stale(&h, stale_after_s)) return busy(l->path, &h);
        else if ((r = take_over(l->path, &h, stale_after_s)) == 1) {
            if (took_over) *took_over = 1;
            if (took_from) *took_from = h;
        }
        if (r != 1) {
            if (read_holder(l->path, &h)) return busy(l->path, &h);
            return t2s_fail(T2S_E_BUSY, "%s: another worker is claiming this folder", l->path);
        }
    }
    l->held = 1;
    /* refresh well within the stale age, so a slow file system never makes a live run look dead */
    l->heartbeat_s = stale_after_s / 10 < 1 ? 1 : stale_after_s / 10 > 60 ? 60 : stale_after_s / 10;
    pthread_mutex_init(&l->mu, NULL);
    pthread_cond_init(&l->cv, NULL);
    l->thread_started = pthread_create(&l->thread, NULL, heartbeat_main, l) == 0;
    if (!l->thread_started) {
        t2s_runlock_release(l);
        return t2s_fail(T2S_E_RUNTIME, "%s: cannot start the lock heartbeat thread", l->path);
    }
    return T2S_OK;
}

void t2s_runlock_release(t2s_runlock *l)
{
    if (!l->held) return;
    if (l->thread_started) {
        pthread_mutex_lock(&l->mu);
        l->stop = 1;
        pthread_cond_signal(&l->cv);
        pthread_mutex_unlock(&l->mu);
        pthread_join(l->thread, NULL);
        l->thread_started = 0;
    }
    pthread_mutex_destroy(&l->mu);
    pthread_cond_destroy(&l->cv);
    /* remove it only when it is still ours (a worker that wrongly judged us stale replaced it) */
    t2s_lock_holder h;
    char host[256];
    this_host(host, sizeof host);
    if (read_holder(l->path, &h) && h.parsed && h.pid == (long)getpid() && !strcmp(h.host, host)) unlink(l->path);
    l->held = 0;
}
