/* core/runlock: the run-folder lock. A live holder (this process, or a fresh heartbeat from
 * another host) refuses a second claim; a dead holder on this host, an expired heartbeat from
 * another host, an expired heartbeat with a reused pid on this host and a half-written file are
 * taken over, and the takeover names the holder;
 * the heartbeat refreshes the file; release leaves a lock that is no longer ours alone; and
 * many workers racing for one stale lock give exactly one winner. */
#define _POSIX_C_SOURCE 200809L
#include <errno.h>
#include <fcntl.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include "core/runlock.h"
#include "testutil.h"

static char tmp[512];

static const char *fresh_dir(const char *name, char *buf, size_t size)
{
    snprintf(buf, size, "%s/%s", tmp, name);
    mkdir(buf, 0755);
    return buf;
}

static void write_lock(const char *dir, const char *host, long pid, double age_s)
{
    char path[700], text[400];
    snprintf(path, sizeof path, "%s/run.lock", dir);
    snprintf(text, sizeof text, "host=%s\npid=%ld\nstarted=%lld\n", host, pid, (long long)time(NULL) - (long long)age_s);
    tu_write_text(path, text);
    struct timespec t[2];
    clock_gettime(CLOCK_REALTIME, &t[0]);
    t[0].tv_sec -= (time_t)age_s;
    t[1] = t[0];
    assert_int_equal(utimensat(AT_FDCWD, path, t, 0), 0);
}

static long dead_pid(void)
{
    pid_t p = fork();
    assert_true(p >= 0);
    if (p == 0) _exit(0);
    assert_int_equal(waitpid(p, NULL, 0), p);
    return (long)p;
}

static void test_live_holder_refuses_and_release_frees(void **state)
{
    char dir[600], host[256];
    fresh_dir("live", dir, sizeof dir);
    t2s_runlock a, b;
    assert_int_equal(t2s_runlock_acquire(&a, dir, 60, NULL, NULL), T2S_OK);
    t2s_lock_holder h;
    assert_int_equal(t2s_runlock_read(dir, &h), 1);
    gethostname(host, sizeof host);
    assert_true(h.parsed);
    assert_string_equal(h.host, host);
    assert_int_equal(h.pid, (long)getpid());
    assert_true(llabs((long long)h.started - (long long)time(NULL)) <= 2);
    /* this process is alive: a second claim is refused, naming the holder */
    assert_int_equal(t2s_runlock_acquire(&b, dir, 60, NULL, NULL), T2S_E_BUSY);
    assert_non_null(strstr(t2s_last_error(), "live run"));
    char pid[32];
    snprintf(pid, sizeof pid, "pid %ld", (long)getpid());
    assert_non_null(strstr(t2s_last_error(), pid));
    t2s_runlock_release(&a);
    assert_int_equal(t2s_runlock_read(dir, &h), 0);
    assert_int_equal(t2s_runlock_acquire(&b, dir, 60, NULL, NULL), T2S_OK);
    t2s_runlock_release(&b);
}

static void test_dead_holder_on_this_host_is_taken_over(void **state)
{
    char dir[600], host[256];
    fresh_dir("dead", dir, sizeof dir);
    gethostname(host, sizeof host);
    long pid = dead_pid();
    write_lock(dir, host, pid, 1); /* young, but its pid is gone: taken over at once */
    t2s_runlock l;
    int took = 0;
    t2s_lock_holder was;
    assert_int_equal(t2s_runlock_acquire(&l, dir, 3600, &took, &was), T2S_OK);
    assert_true(took);
    assert_int_equal(was.pid, pid);
    t2s_lock_holder h;
    assert_int_equal(t2s_runlock_read(dir, &h), 1);
    assert_int_equal(h.pid, (long)getpid());
    t2s_runlock_release(&l);
}

/* our own pid (alive) but a heartbeat long gone: the pid was reused after the holder died */
static void test_old_heartbeat_on_this_host_is_taken_over(void **state)
{
    char dir[600], host[256];
    fresh_dir("reused", dir, sizeof dir);
    gethostname(host, sizeof host);
    write_lock(dir, host, (long)getpid(), 1000);
    t2s_runlock l;
    int took = 0;
    assert_int_equal(t2s_runlock_acquire(&l, dir, 60, &took, NULL), T2S_OK);
    assert_true(took);
    t2s_runlock_release(&l);
}

static void test_other_host_needs_an_expired_heartbeat(void **state)
{
    char dir[600];
    fresh_dir("remote", dir, sizeof dir);
    t2s_runlock l;
    int took = 0;
    /* another host's pid cannot be asked: a recent heartbeat means alive, whatever the pid */
    write_lock(dir, "some-other-node", 1, 30);
    assert_int_equal(t2s_runlock_acquire(&l, dir, 60, &took, NULL), T2S_E_BUSY);
    assert_non_null(strstr(t2s_last_error(), "some-other-node"));
    write_lock(dir, "some-other-node", 1, 120);
    assert_int_equal(t2s_runlock_acquire(&l, dir, 60, &took, NULL), T2S_OK);
    assert_true(took);
    t2s_runlock_release(&l);
}

static void test_half_written_lock(void **state)
{
    char dir[600], path[700];
    fresh_dir("empty", dir, sizeof dir);
    snprintf(path, sizeof path, "%s/run.lock", dir);
    tu_write_text(path, ""); /* a writer between open and write, or one that died there */
    t2s_runlock l;
    int took = 0;
    assert_int_equal(t2s_runlock_acquire(&l, dir, 60, &took, NULL), T2S_E_BUSY);
    struct timespec t[2];
    clock_gettime(CLOCK_REALTIME, &t[0]);
    t[0].tv_sec -= 120;
    t[1] = t[0];
    assert_int_equal(utimensat(AT_FDCWD, path, t, 0), 0);
    assert_int_equal(t2s_runlock_acquire(&l, dir, 60, &took, NULL), T2S_OK);
    assert_true(took);
    t2s_runlock_release(&l);
}

static void test_heartbeat_refreshes_and_release_keeps_a_foreign_lock(void **state)
{
    char dir[600], path[700];
    fresh_dir("beat", dir, sizeof dir);
    snprintf(path, sizeof path, "%s/run.lock", dir);
    t2s_runlock l;
    assert_int_equal(t2s_runlock_acquire(&l, dir, 5, NULL, NULL), T2S_OK); /* heartbeat every 1 s */
    struct timespec t[2];
    clock_gettime(CLOCK_REALTIME, &t[0]);
    t[0].tv_sec -= 1000;
    t[1] = t[0];
    assert_int_equal(utimensat(AT_FDCWD, path, t, 0), 0);
    sleep(3);
    t2s_lock_holder h;
    assert_int_equal(t2s_runlock_read(dir, &h), 1);
    if (h.heartbeat_age_s > 2.5) fail_msg("the heartbeat did not refresh run.lock (last refresh %.1f s ago)", h.heartbeat_age_s);
    /* someone replaced our lock (they judged us dead): releasing must not delete theirs */
    write_lock(dir, "some-other-node", 4242, 0);
    t2s_runlock_release(&l);
    assert_int_equal(t2s_runlock_read(dir, &h), 1);
    assert_int_equal(h.pid, 4242);
}

/* Eight workers released at once onto one stale lock: exactly one wins. The winner keeps the
 * lock (and its process) a while, so that a late loser cannot take over a dead winner's lock. */
static void test_racing_takeover_has_one_winner(void **state)
{
    enum { WORKERS = 8, ROUNDS = 5 };
    for (int round = 0; round < ROUNDS; round++) {
        char dir[600], name[32];
        snprintf(name, sizeof name, "race%d", round);
        fresh_dir(name, dir, sizeof dir);
        write_lock(dir, "some-other-node", 1, 1000);
        int go[2];
        assert_int_equal(pipe(go), 0);
        pid_t kids[WORKERS];
        for (int i = 0; i < WORKERS; i++) {
            kids[i] = fork();
            assert_true(kids[i] >= 0);
            if (kids[i] == 0) {
                close(go[1]);
                char c;
                if (read(go[0], &c, 1) != 0) _exit(3); /* EOF: every worker starts together */
                t2s_runlock l;
                if (t2s_runlock_acquire(&l, dir, 60, NULL, NULL) != T2S_OK) _exit(1);
                sleep(2);
                t2s_runlock_release(&l);
                _exit(0);
            }
        }
        close(go[0]);
        close(go[1]);
        int winners = 0;
        for (int i = 0; i < WORKERS; i++) {
            int st;
            assert_int_equal(waitpid(kids[i], &st, 0), kids[i]);
            assert_true(WIFEXITED(st) && WEXITSTATUS(st) <= 1);
            winners += WEXITSTATUS(st) == 0;
        }
        if (winners != 1) fail_msg("round %d: %d of %d workers took the stale lock (want exactly 1)", round, winners, WORKERS);
    }
}

int main(void)
{
    tu_tmpdir(tmp, sizeof tmp);
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_live_holder_refuses_and_release_frees),
        cmocka_unit_test(test_dead_holder_on_this_host_is_taken_over),
        cmocka_unit_test(test_old_heartbeat_on_this_host_is_taken_over),
        cmocka_unit_test(test_other_host_needs_an_expired_heartbeat),
        cmocka_unit_test(test_half_written_lock),
        cmocka_unit_test(test_heartbeat_refreshes_and_release_keeps_a_foreign_lock),
        cmocka_unit_test(test_racing_takeover_has_one_winner),
    };
    int failed = tu_run_tests(tests, NULL, NULL);
    if (!failed) tu_rmtree(tmp);
    return tu_exit(failed);
}
