/*
 * The lock-order check (server/base/lock_order.h): in a checked build a
 * lock taken while one of the same or a higher rank is held aborts, and so
 * do a lock taken twice and a release by a thread that does not hold it;
 * the one nesting server/README.md allows (the Redis request lock, then
 * the resolver's) and a condition wait do not.  Each case runs in a child
 * process, so an abort is observed rather than suffered.
 */
#include <pthread.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/wait.h>
#include <unistd.h>

#include "base/clock.h"
#include "base/lock_order.h"
#include "check.h"

static ms_mutex leaf_a, leaf_b, request, resolver;

static void two_leaves(void)
{
    ms_mutex_lock(&leaf_a);
    ms_mutex_lock(&leaf_b); /* both LOCK_LEAF: never held together */
}

static void allowed_nesting(void)
{
    ms_mutex_lock(&request);
    ms_mutex_lock(&resolver);
    ms_mutex_unlock(&resolver);
    ms_mutex_lock(&leaf_a); /* a leaf below both */
    ms_mutex_unlock(&leaf_a);
    ms_mutex_unlock(&request);
    ms_mutex_lock(&leaf_a); /* and a leaf alone, after */
    ms_mutex_unlock(&leaf_a);
}

static void inverted(void)
{
    ms_mutex_lock(&resolver);
    ms_mutex_lock(&request);
}

static void taken_twice(void)
{
    ms_mutex_lock(&leaf_a);
    ms_mutex_lock(&leaf_a);
}

static void released_unheld(void)
{
    ms_mutex_unlock(&leaf_b);
}

static void *hold_forever(void *arg)
{
    (void)arg;
    ms_mutex_lock(&leaf_b);
    pause();
    return NULL;
}

/* Another thread's locks are not this thread's: it may take leaf_a. */
static void other_thread_holds(void)
{
    pthread_t t;
    pthread_create(&t, NULL, hold_forever, NULL);
    usleep(20000);
    ms_mutex_lock(&leaf_a);
    ms_mutex_unlock(&leaf_a);
}

static void condition_wait(void)
{
    pthread_cond_t c;
    clock_cond_init(&c);
    struct timespec until;
    clock_deadline_after_ms(&until, 5);
    ms_mutex_lock(&leaf_a);
    ms_cond_timedwait(&c, &leaf_a, &until);
    CHECK(ms_mutex_held(&leaf_a));
    ms_mutex_unlock(&leaf_a);
    CHECK(!ms_mutex_held(&leaf_a));
    ms_mutex_lock(&leaf_b); /* leaf_a's record went with its release */
    ms_mutex_unlock(&leaf_b);
    exit(check_failed ? 1 : 0);
}

/* Runs f in a child; 1 if it aborted (SIGABRT), 0 if it returned and
 * exited 0, -1 otherwise. */
static int aborts(void (*f)(void))
{
    fflush(NULL);
    pid_t pid = fork();
    if (pid == 0) {
        f();
        _exit(0);
    }
    int st = 0;
    waitpid(pid, &st, 0);
    if (WIFSIGNALED(st) && WTERMSIG(st) == SIGABRT)
        return 1;
    return WIFEXITED(st) && WEXITSTATUS(st) == 0 ? 0 : -1;
}

int main(void)
{
#if !MECANUM_CHECKED
    puts("SKIPPED: the lock-order check exists in checked builds only (MECANUM_CHECKED=ON)");
    return 77;
#endif
    CHECK(ms_mutex_init(&leaf_a, LOCK_LEAF, "leaf a") == 0);
    CHECK(ms_mutex_init(&leaf_b, LOCK_LEAF, "leaf b") == 0);
    CHECK(ms_mutex_init(&request, LOCK_REDIS_REQUEST, "redis request") == 0);
    CHECK(ms_mutex_init(&resolver, LOCK_REDIS_RESOLVER, "redis resolver") == 0);
    CHECK(aborts(two_leaves) == 1);
    CHECK(aborts(inverted) == 1);
    CHECK(aborts(taken_twice) == 1);
    CHECK(aborts(released_unheld) == 1);
    CHECK(aborts(allowed_nesting) == 0);
    CHECK(aborts(other_thread_holds) == 0);
    CHECK(aborts(condition_wait) == 0);
    return check_summary("test_lock_order");
}
