/*
 * test_redis_resolve.c - server/jobs/redis/client/redis_resolve.c: Redis's host name is
 * looked up off the caller's thread, and a lookup that hangs blocks nobody.
 *
 * The test links redis_resolve.c with -Wl,--wrap=getaddrinfo and
 * --wrap=pthread_mutex_destroy (tests/CMakeLists.txt).  The getaddrinfo
 * wrapper answers names ending in ".test" as the test scripts them:
 *   hang.test  blocks until the test releases it, then answers 10.9.9.9;
 *   flip.test  answers the address in `flip_answer`, or fails when empty;
 *   fail.test  fails (EAI_NONAME);
 * any other name goes to the real getaddrinfo.  The destroy wrapper counts
 * the resolver states freed, so the test sees a detached lookup free the
 * state it outlived (use after free: ASan's build).
 *
 * No timed assertions: waits are loops with a generous cap that only
 * detect a hang.  If redis_resolver_addr or _refresh blocked on a hanging
 * lookup, the test would hang and ctest's timeout fails it.
 */
#include <errno.h>
#include <netdb.h>
#include <pthread.h>
#include <stdatomic.h>
#include <stdio.h>
#include <string.h>
#include <time.h>

#include "check.h"
#include "jobs/redis/client/redis_resolve.h"

int __real_getaddrinfo(const char *node, const char *service, const struct addrinfo *hints,
                       struct addrinfo **res);
int __wrap_getaddrinfo(const char *node, const char *service, const struct addrinfo *hints,
                       struct addrinfo **res);
int __real_pthread_mutex_destroy(pthread_mutex_t *m);
int __wrap_pthread_mutex_destroy(pthread_mutex_t *m);

static pthread_mutex_t gate_lock = PTHREAD_MUTEX_INITIALIZER;
static pthread_cond_t gate_cond = PTHREAD_COND_INITIALIZER;
static int hang_entered, hang_released;
static char flip_answer[64];
static atomic_int lookups, destroyed;

int __wrap_getaddrinfo(const char *node, const char *service, const struct addrinfo *hints,
                       struct addrinfo **res)
{
    atomic_fetch_add(&lookups, 1);
    if (strcmp(node, "hang.test") == 0) {
        pthread_mutex_lock(&gate_lock);
        hang_entered = 1;
        pthread_cond_broadcast(&gate_cond);
        while (!hang_released)
            pthread_cond_wait(&gate_cond, &gate_lock);
        pthread_mutex_unlock(&gate_lock);
        return __real_getaddrinfo("10.9.9.9", service, hints, res);
    }
    if (strcmp(node, "flip.test") == 0) {
        pthread_mutex_lock(&gate_lock);
        char answer[64];
        snprintf(answer, sizeof answer, "%s", flip_answer);
        pthread_mutex_unlock(&gate_lock);
        return answer[0] ? __real_getaddrinfo(answer, service, hints, res) : EAI_NONAME;
    }
    if (strcmp(node, "fail.test") == 0)
        return EAI_NONAME;
    return __real_getaddrinfo(node, service, hints, res);
}

int __wrap_pthread_mutex_destroy(pthread_mutex_t *m)
{
    atomic_fetch_add(&destroyed, 1);
    return __real_pthread_mutex_destroy(m);
}

static void nap(void)
{
    nanosleep(&(struct timespec){.tv_sec = 0, .tv_nsec = 2000000}, NULL);
}

/* Waits (hang detector: 30 s) until r has finished `n` lookups. */
static int await_done(redis_resolver *r, unsigned long n)
{
    for (int i = 0; i < 15000; i++) {
        unsigned long done, failed;
        redis_resolver_counts(r, &done, &failed);
        if (done >= n)
            return 1;
        nap();
    }
    return 0;
}

static void test_numeric(void)
{
    const char *hosts[] = {"10.0.0.5", "::1", "fd00::5"};
    for (int i = 0; i < 3; i++) {
        redis_resolver *r = NULL;
        CHECK(redis_resolver_new(hosts[i], &r) == 0);
        char addr[64];
        const int before = atomic_load(&lookups);
        CHECK(redis_resolver_addr(r, addr, sizeof addr) == 1);
        CHECK(strcmp(addr, hosts[i]) == 0);
        CHECK(redis_resolver_refresh(r, 0) == 0); /* nothing to look up */
        CHECK(atomic_load(&lookups) == before);
        redis_resolver_free(r);
    }
}

static void test_real_name(void)
{
    redis_resolver *r = NULL;
    CHECK(redis_resolver_new("localhost", &r) == 0);
    char addr[64];
    CHECK(redis_resolver_addr(r, addr, sizeof addr) == 0); /* none before a lookup */
    CHECK(addr[0] == '\0');
    CHECK(redis_resolver_refresh(r, 0) == 1);
    CHECK(await_done(r, 1));
    CHECK(redis_resolver_addr(r, addr, sizeof addr) == 1);
    CHECK(strcmp(addr, "127.0.0.1") == 0 || strcmp(addr, "::1") == 0);
    redis_resolver_free(r);
}

/* The caller never waits for a lookup that hangs, and may free the
 * resolver while it runs: the lookup frees the state when it returns. */
static void test_hanging_lookup(void)
{
    redis_resolver *r = NULL;
    CHECK(redis_resolver_new("hang.test", &r) == 0);
    CHECK(redis_resolver_refresh(r, 0) == 1);
    pthread_mutex_lock(&gate_lock);
    while (!hang_entered)
        pthread_cond_wait(&gate_cond, &gate_lock);
    pthread_mutex_unlock(&gate_lock);

    char addr[64];
    CHECK(redis_resolver_addr(r, addr, sizeof addr) == 0); /* answers now, with none */
    CHECK(redis_resolver_refresh(r, 0) == 0);             /* one lookup at a time */
    const int destroyed_before = atomic_load(&destroyed);
    redis_resolver_free(r);
    CHECK(atomic_load(&destroyed) == destroyed_before); /* the lookup still holds it */

    pthread_mutex_lock(&gate_lock);
    hang_released = 1;
    pthread_cond_broadcast(&gate_cond);
    pthread_mutex_unlock(&gate_lock);
    int freed = 0;
    for (int i = 0; i < 15000 && !freed; i++) {
        freed = atomic_load(&destroyed) == destroyed_before + 1;
        if (!freed)
            nap();
    }
    CHECK(freed);
}

/* A failed lookup keeps the old address; a later one replaces it; a name
 * that fails is not looked up again within min_gap_s. */
static void test_failures_and_changes(void)
{
    redis_resolver *r = NULL;
    CHECK(redis_resolver_new("fail.test", &r) == 0);
    CHECK(redis_resolver_refresh(r, 0) == 1);
    CHECK(await_done(r, 1));
    unsigned long done, failed;
    redis_resolver_counts(r, &done, &failed);
    CHECK(done == 1 && failed == 1);
    char addr[64];
    CHECK(redis_resolver_addr(r, addr, sizeof addr) == 0);
    CHECK(redis_resolver_refresh(r, 3600) == 0); /* too soon */
    CHECK(redis_resolver_refresh(r, 0) == 1);
    CHECK(await_done(r, 2));
    redis_resolver_free(r);

    snprintf(flip_answer, sizeof flip_answer, "10.1.1.1");
    CHECK(redis_resolver_new("flip.test", &r) == 0);
    CHECK(redis_resolver_refresh(r, 0) == 1);
    CHECK(await_done(r, 1));
    CHECK(redis_resolver_addr(r, addr, sizeof addr) == 1 && strcmp(addr, "10.1.1.1") == 0);

    pthread_mutex_lock(&gate_lock);
    flip_answer[0] = '\0';
    pthread_mutex_unlock(&gate_lock);
    CHECK(redis_resolver_refresh(r, 0) == 1);
    CHECK(await_done(r, 2));
    CHECK(redis_resolver_addr(r, addr, sizeof addr) == 1 && strcmp(addr, "10.1.1.1") == 0);

    pthread_mutex_lock(&gate_lock);
    snprintf(flip_answer, sizeof flip_answer, "fd00::7");
    pthread_mutex_unlock(&gate_lock);
    CHECK(redis_resolver_refresh(r, 0) == 1);
    CHECK(await_done(r, 3));
    CHECK(redis_resolver_addr(r, addr, sizeof addr) == 1 && strcmp(addr, "fd00::7") == 0);
    redis_resolver_counts(r, &done, &failed);
    CHECK(done == 3 && failed == 1);
    redis_resolver_free(r);
}

static void test_bad_host(void)
{
    char longname[300];
    memset(longname, 'a', sizeof longname - 1);
    longname[sizeof longname - 1] = '\0';
    redis_resolver *r = (redis_resolver *)&r;
    CHECK(redis_resolver_new(longname, &r) == -ENAMETOOLONG);
    CHECK(r == NULL);
    redis_resolver_free(NULL); /* a no-op, like free(NULL) */
}

int main(void)
{
    test_numeric();
    test_real_name();
    test_hanging_lookup();
    test_failures_and_changes();
    test_bad_host();
    return check_summary("test_redis_resolve");
}
