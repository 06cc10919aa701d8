/*
 * test_init_fail.c - pthread set-up failures in the server's constructors.
 *
 * glibc's pthread_mutex_init and pthread_cond_init never fail on Linux, so
 * their error paths cannot be reached by load.  This test links the server
 * library with `-Wl,--wrap` for pthread_mutex_init, pthread_cond_init,
 * pthread_condattr_init, pthread_condattr_setclock and pthread_create
 * (tests/CMakeLists.txt): references from our objects go to the __wrap_*
 * functions below; libmicrohttpd's, a shared library's, do not.  Each
 * wrapper forwards to the real call, except the Nth call of the five over
 * a run, which fails with EAGAIN (what pthread_create and the inits return
 * when out of resources).
 *
 * For N = 1, 2, ... until a run reaches no Nth call, server_start (with
 * --redis, so the Redis dispatcher's constructor runs too; the URL names a
 * closed port: nothing connects) and budget_create must fail cleanly:
 * an error return, *out NULL, and every mutex, condition variable,
 * condition attribute and thread they made destroyed or joined (the
 * destroy/join wrappers count them back).  The run that succeeds is
 * stopped and must leave the same balance.  Memory: LeakSanitizer in the
 * ASan build.
 */
#include <errno.h>
#include <pthread.h>
#include <stdatomic.h>
#include <stdio.h>
#include <stdlib.h>

#include "sched/budget.h"
#include "check.h"
#include "http/config.h"
#include "main/http_server.h"

int __real_pthread_mutex_init(pthread_mutex_t *m, const pthread_mutexattr_t *a);
int __real_pthread_mutex_destroy(pthread_mutex_t *m);
int __real_pthread_cond_init(pthread_cond_t *c, const pthread_condattr_t *a);
int __real_pthread_cond_destroy(pthread_cond_t *c);
int __real_pthread_condattr_init(pthread_condattr_t *a);
int __real_pthread_condattr_destroy(pthread_condattr_t *a);
int __real_pthread_condattr_setclock(pthread_condattr_t *a, clockid_t id);
int __real_pthread_create(pthread_t *t, const pthread_attr_t *a, void *(*fn)(void *), void *arg);
int __real_pthread_join(pthread_t t, void **ret);

int __wrap_pthread_mutex_init(pthread_mutex_t *m, const pthread_mutexattr_t *a);
int __wrap_pthread_mutex_destroy(pthread_mutex_t *m);
int __wrap_pthread_cond_init(pthread_cond_t *c, const pthread_condattr_t *a);
int __wrap_pthread_cond_destroy(pthread_cond_t *c);
int __wrap_pthread_condattr_init(pthread_condattr_t *a);
int __wrap_pthread_condattr_destroy(pthread_condattr_t *a);
int __wrap_pthread_condattr_setclock(pthread_condattr_t *a, clockid_t id);
int __wrap_pthread_create(pthread_t *t, const pthread_attr_t *a, void *(*fn)(void *), void *arg);
int __wrap_pthread_join(pthread_t t, void **ret);

static atomic_long calls;   /* set-up calls since arm() */
static atomic_long fail_at; /* 1-based call to fail; 0: none */
static atomic_long injected;
/* made minus destroyed: mutexes, condition variables, attributes, threads */
static atomic_long live_mutex, live_cond, live_attr, live_thread;

static int should_fail(void)
{
    long k = atomic_fetch_add(&calls, 1) + 1;
    if (k != atomic_load(&fail_at))
        return 0;
    atomic_fetch_add(&injected, 1);
    return 1;
}

int __wrap_pthread_mutex_init(pthread_mutex_t *m, const pthread_mutexattr_t *a)
{
    if (should_fail())
        return EAGAIN;
    int rc = __real_pthread_mutex_init(m, a);
    if (rc == 0)
        atomic_fetch_add(&live_mutex, 1);
    return rc;
}

int __wrap_pthread_mutex_destroy(pthread_mutex_t *m)
{
    atomic_fetch_sub(&live_mutex, 1);
    return __real_pthread_mutex_destroy(m);
}

int __wrap_pthread_cond_init(pthread_cond_t *c, const pthread_condattr_t *a)
{
    if (should_fail())
        return EAGAIN;
    int rc = __real_pthread_cond_init(c, a);
    if (rc == 0)
        atomic_fetch_add(&live_cond, 1);
    return rc;
}

int __wrap_pthread_cond_destroy(pthread_cond_t *c)
{
    atomic_fetch_sub(&live_cond, 1);
    return __real_pthread_cond_destroy(c);
}

int __wrap_pthread_condattr_init(pthread_condattr_t *a)
{
    if (should_fail())
        return EAGAIN;
    int rc = __real_pthread_condattr_init(a);
    if (rc == 0)
        atomic_fetch_add(&live_attr, 1);
    return rc;
}

int __wrap_pthread_condattr_destroy(pthread_condattr_t *a)
{
    atomic_fetch_sub(&live_attr, 1);
    return __real_pthread_condattr_destroy(a);
}

int __wrap_pthread_condattr_setclock(pthread_condattr_t *a, clockid_t id)
{
    return should_fail() ? EINVAL : __real_pthread_condattr_setclock(a, id);
}

int __wrap_pthread_create(pthread_t *t, const pthread_attr_t *a, void *(*fn)(void *), void *arg)
{
    if (should_fail())
        return EAGAIN;
    int rc = __real_pthread_create(t, a, fn, arg);
    if (rc == 0)
        atomic_fetch_add(&live_thread, 1);
    return rc;
}

int __wrap_pthread_join(pthread_t t, void **ret)
{
    int rc = __real_pthread_join(t, ret);
    if (rc == 0)
        atomic_fetch_sub(&live_thread, 1);
    return rc;
}

static void arm(long n)
{
    atomic_store(&calls, 0);
    atomic_store(&injected, 0);
    atomic_store(&fail_at, n);
}

static int balanced(void)
{
    return atomic_load(&live_mutex) == 0 && atomic_load(&live_cond) == 0 &&
           atomic_load(&live_attr) == 0 && atomic_load(&live_thread) == 0;
}

static void report_unbalanced(const char *what, long n)
{
    fprintf(stderr, "%s, failing call %ld: live mutexes %ld, conds %ld, attrs %ld, threads %ld\n", what, n,
            atomic_load(&live_mutex), atomic_load(&live_cond), atomic_load(&live_attr),
            atomic_load(&live_thread));
}

/* Returns the number of set-up calls the successful run made. */
static long server_runs(const char *what, int with_redis)
{
    static char args[][24] = {"test_init_fail", "--port", "0", "--bind", "127.0.0.1", "--quiet",
                              "--redis", "redis://127.0.0.1:1"};
    char *argv[] = {args[0], args[1], args[2], args[3], args[4], args[5], args[6], args[7], NULL};
    server_config cfg;
    CHECK(config_load(&cfg, with_redis ? 8 : 6, argv, stdout, stderr) == 0);
    for (long n = 1;; n++) {
        arm(n);
        server *s = (server *)1;
        int rc = server_start(&cfg, &s);
        long reached = atomic_load(&injected);
        arm(0);
        if (!reached) { /* every set-up call succeeded */
            CHECK(rc == 0 && s != NULL);
            server_stop(s);
            CHECK(balanced());
            return n - 1;
        }
        CHECK(rc < 0);
        CHECK(s == NULL);
        if (!balanced()) {
            report_unbalanced(what, n);
            CHECK(0);
        }
    }
}

static void budget_runs(void)
{
    for (long n = 1;; n++) {
        arm(n);
        budget *b = budget_create(1 << 20);
        long reached = atomic_load(&injected);
        arm(0);
        if (!reached) {
            CHECK(b != NULL);
            CHECK(budget_destroy(b) == 0);
            CHECK(balanced());
            return;
        }
        CHECK(b == NULL);
        if (!balanced()) {
            report_unbalanced("budget_create", n);
            CHECK(0);
        }
    }
}

int main(void)
{
    budget_runs();
    long plain = server_runs("server_start", 0);
    long redis = server_runs("server_start --redis", 1);
    printf("set-up calls: server %ld, with --redis %ld\n", plain, redis);
    /* the failing paths were exercised at all: workers, watchdog, dispatcher
     * threads and their locks, and the Redis dispatcher's on top */
    CHECK(plain >= 10);
    CHECK(redis > plain);
    return check_summary("test_init_fail");
}
