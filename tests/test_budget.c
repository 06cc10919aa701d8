/*
 * The memory budget: reservations fit or are refused against the limit,
 * peak and use balance, a waiting reserver wakes when another thread
 * releases (an event, not a sleep), the default follows the rule in
 * budget.h.  Meant to run under TSan too.
 */
#include <errno.h>
#include <pthread.h>
#include <stdatomic.h>

#include "sched/budget.h"
#include "check.h"

typedef struct churn {
    budget *b;
    atomic_int *done;
} churn;

/* Many threads reserving and releasing: use never exceeds the limit. */
static void *churn_main(void *arg)
{
    churn *c = arg;
    for (int i = 0; i < 2000; i++) {
        size_t n = (size_t)(i % 7 + 1) * 100;
        if (budget_reserve(c->b, n, -1) == 0) {
            size_t u = budget_used(c->b);
            if (u > budget_limit(c->b))
                atomic_fetch_add(c->done, 1000000); /* fails the check below */
            budget_release(c->b, n);
        }
    }
    atomic_fetch_add(c->done, 1);
    return NULL;
}

typedef struct waiter {
    budget *b;
    int rc;
} waiter;

static void *wait_main(void *arg)
{
    waiter *w = arg;
    w->rc = budget_reserve(w->b, 600, -1); /* blocks until the main thread releases */
    return NULL;
}

int main(void)
{
    CHECK(budget_create(0) == NULL);
    budget *b = budget_create(1000);
    CHECK(b != NULL);
    CHECK(budget_try_reserve(b, 0) == 0);
    CHECK(budget_try_reserve(b, 600) == 0);
    CHECK(budget_try_reserve(b, 401) == -EAGAIN);
    CHECK(budget_try_reserve(b, 400) == 0);
    CHECK(budget_used(b) == 1000);
    CHECK(budget_reserve(b, 1001, -1) == -E2BIG);
    CHECK(!budget_could_fit(b, 1001) && budget_could_fit(b, 1000));
    CHECK(budget_reserve(b, 1, 20) == -ETIMEDOUT); /* full: times out */
    budget_release(b, 400);

    /* A waiter blocked on a full budget runs once 600 bytes come back. */
    waiter w = {b, 1};
    pthread_t t;
    CHECK(pthread_create(&t, NULL, wait_main, &w) == 0);
    budget_release(b, 600);
    pthread_join(t, NULL);
    CHECK(w.rc == 0 && budget_used(b) == 600);
    budget_release(b, 600);

    budget_stats st;
    budget_get_stats(b, &st);
    CHECK(st.limit == 1000 && st.used == 0 && st.peak == 1000);
    CHECK(st.refusals == 2); /* the 401 and the timed-out 1 */

    atomic_int done = 0;
    churn c = {b, &done};
    pthread_t th[4];
    for (int i = 0; i < 4; i++)
        CHECK(pthread_create(&th[i], NULL, churn_main, &c) == 0);
    for (int i = 0; i < 4; i++)
        pthread_join(th[i], NULL);
    CHECK(atomic_load(&done) == 4);
    CHECK(budget_destroy(b) == 0);

    /* Leak report: destroy returns what is still reserved. */
    b = budget_create(10);
    CHECK(budget_try_reserve(b, 7) == 0);
    CHECK(budget_destroy(b) == 7);

    const size_t MiB = (size_t)1 << 20, GiB = (size_t)1 << 30;
    CHECK(budget_default_from(0, 8 * GiB) == 4 * GiB);     /* half of physical */
    CHECK(budget_default_from(2 * GiB, 8 * GiB) == 1 * GiB); /* cgroup is lower */
    CHECK(budget_default_from(16 * GiB, 2 * GiB) == 1 * GiB); /* physical is lower */
    CHECK(budget_default_from(0, 64 * GiB) == 4 * GiB);    /* cap */
    CHECK(budget_default_from(100 * MiB, 0) == 64 * MiB);  /* floor */
    CHECK(budget_default_from(0, 0) == 64 * MiB);          /* nothing known */
    CHECK(budget_default_bytes() >= 64 * MiB && budget_default_bytes() <= 4 * GiB);
    /* budget_charge counts memory held already, past the limit: every
     * reservation is refused until enough comes back (no wrap-around of
     * limit - used), and the peak tells the truth */
    budget *over = budget_create(1000);
    CHECK(over != NULL);
    CHECK(budget_try_reserve(over, 900) == 0);
    budget_charge(over, 300);
    CHECK(budget_used(over) == 1200);
    CHECK(budget_try_reserve(over, 1) == -EAGAIN);
    CHECK(budget_reserve(over, 1, 20) == -ETIMEDOUT);
    budget_release(over, 300);
    CHECK(budget_try_reserve(over, 101) == -EAGAIN && budget_try_reserve(over, 100) == 0);
    budget_get_stats(over, &st);
    CHECK(st.used == 1000 && st.peak == 1200);
    budget_release(over, 1000);
    CHECK(budget_destroy(over) == 0);
    return check_summary("test_budget");
}
