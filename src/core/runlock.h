/* One output folder, one run: a lock file DIR/run.lock claimed with open(O_CREAT | O_EXCL)
 * (atomic on local file systems and on NFSv3+, unlike flock, which NFS may not honour across
 * hosts). It holds the holder's host, pid and start time. While held, a heartbeat thread
 * refreshes the file's modification time, so that a worker on another host can tell a live
 * holder from a dead one without seeing its processes.
 *
 * A lock is stale, and is taken over, when its holder is gone:
 *  - its heartbeat is older than stale_after_s (any host; on this one the pid may have been
 *    reused since), or
 *  - same host: the holder's pid no longer exists (checked with kill(pid, 0)), at once.
 * Takeover is serialised by a second O_EXCL file (run.lock.takeover), so two workers that both
 * found the lock stale never both win. */
#ifndef T2S_CORE_RUNLOCK_H
#define T2S_CORE_RUNLOCK_H

#include <pthread.h>
#include <stdint.h>

#include "core/status.h"

#define T2S_LOCK_STALE_DEFAULT_S 600.0

typedef struct t2s_lock_holder {
    char host[256];
    long pid;
    int64_t started;    /* unix seconds */
    double heartbeat_age_s; /* seconds since the file was last refreshed */
    int parsed;         /* 0: the file was empty or unreadable (being written, or damaged) */
} t2s_lock_holder;

typedef struct t2s_runlock {
    char path[1100];
    int held;
    double heartbeat_s;
    pthread_t thread;
    int thread_started;
    pthread_mutex_t mu;
    pthread_cond_t cv;
    int stop;
} t2s_runlock;

/* Claim DIR/run.lock. stale_after_s <= 0 means T2S_LOCK_STALE_DEFAULT_S. On success *took_over
 * (when not NULL) says whether a stale lock was replaced, and took_from describes its holder.
 * A lock held by a live holder gives T2S_E_BUSY with a line naming the holder. */
t2s_status t2s_runlock_acquire(t2s_runlock *l, const char *dir, double stale_after_s, int *took_over,
                               t2s_lock_holder *took_from);
/* Stop the heartbeat and remove the lock (only when this process holds it). */
void t2s_runlock_release(t2s_runlock *l);

/* Read DIR/run.lock. Returns 1 when a lock file exists (holder filled in), 0 when none. */
int t2s_runlock_read(const char *dir, t2s_lock_holder *h);
/* Whether the holder described by h counts as gone, by the rules above. */
int t2s_runlock_is_stale(const t2s_lock_holder *h, double stale_after_s);
/* The stale age from T2S_LOCK_STALE (seconds) when set, else the default. */
double t2s_runlock_default_stale(void);

#endif
