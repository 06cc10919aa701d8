/*
 * The worker pool: every submitted item runs exactly once, batches are
 * all-or-nothing against the queue bound, fair order between clients on
 * one worker, per-client caps, admission by the budget (a batch waits for
 * its cost, starts unreserved after its deadline, can never exceed the
 * limit), idle waiting, shutdown refusing new work, and preemption (an
 * item calling pool_yield runs another client's waiting item in its place,
 * never its own client's, nor one whose cost does not fit the budget now).
 * Waits on events (a gate the test opens, a flag the other item sets),
 * never on sleeps.  Meant to run under TSan too.
 */
#include <errno.h>
#include <pthread.h>
#include <stdatomic.h>
#include <stdlib.h>
#include <string.h>
#include <sched.h>

#include "check.h"
#include "base/clock.h"
#include "sched/pool.h"

/* A gate: work that blocks until the test opens it, and says it started. */
typedef struct gate {
    pthread_mutex_t lock;
    pthread_cond_t cond;
    int started, open;
} gate;

static void gate_init(gate *g)
{
    pthread_mutex_init(&g->lock, NULL);
    pthread_cond_init(&g->cond, NULL);
    g->started = g->open = 0;
}

static void gate_wait_started(gate *g)
{
    pthread_mutex_lock(&g->lock);
    while (!g->started)
        pthread_cond_wait(&g->cond, &g->lock);
    pthread_mutex_unlock(&g->lock);
}

static void gate_open(gate *g)
{
    pthread_mutex_lock(&g->lock);
    g->open = 1;
    pthread_cond_broadcast(&g->cond);
    pthread_mutex_unlock(&g->lock);
}

typedef struct counted {
    pool_item item;
    atomic_int *runs;
    int id, *order, *pos;
    pthread_mutex_t *lock;
    gate *gate;           /* blocks on it when set */
    size_t reserved_seen; /* item.reserved as work saw it */
} counted;

static void count_work(pool_item *it)
{
    counted *c = (counted *)it;
    c->reserved_seen = it->reserved;
    if (c->gate) {
        pthread_mutex_lock(&c->gate->lock);
        c->gate->started = 1;
        pthread_cond_broadcast(&c->gate->cond);
        while (!c->gate->open)
            pthread_cond_wait(&c->gate->cond, &c->gate->lock);
        pthread_mutex_unlock(&c->gate->lock);
    }
    atomic_fetch_add(c->runs, 1);
    if (c->order) {
        pthread_mutex_lock(c->lock);
        c->order[(*c->pos)++] = c->id;
        pthread_mutex_unlock(c->lock);
    }
}

typedef struct submitter {
    pool *p;
    counted items[200];
    atomic_int *runs;
    int accepted;
} submitter;

static void *submit_many(void *arg)
{
    submitter *s = arg;
    for (int i = 0; i < 200; i++) {
        s->items[i] = (counted){.item.work = count_work, .runs = s->runs};
        while (pool_submit(s->p, &s->items[i].item) == -EAGAIN)
            sched_yield();
        s->accepted++;
    }
    return NULL;
}

static void test_many_submitters(void)
{
    pool *p = NULL;
    CHECK(pool_create(0, 4, &p) == -EINVAL && p == NULL);
    CHECK(pool_create(4, 16, &p) == 0);
    atomic_int runs;
    atomic_init(&runs, 0);
    static submitter subs[4];
    pthread_t th[4];
    for (int i = 0; i < 4; i++) {
        subs[i] = (submitter){.p = p, .runs = &runs};
        pthread_create(&th[i], NULL, submit_many, &subs[i]);
    }
    for (int i = 0; i < 4; i++)
        pthread_join(th[i], NULL);
    CHECK(pool_wait_idle(p, 10000) == 0);
    CHECK(atomic_load(&runs) == 800);
    pool_stats st;
    pool_get_stats(p, &st);
    CHECK(st.completed == 800 && st.queued == 0 && st.busy == 0);
    CHECK(st.batches_per_s > 0); /* the drain rate was measured */
    pool_destroy(p);
}

typedef struct rig {
    pool *p;
    atomic_int runs;
    int order[16], pos;
    pthread_mutex_t lock;
    counted c[16];
    gate g;
} rig;

static void rig_init(rig *r, pool *p)
{
    memset(r, 0, sizeof *r);
    r->p = p;
    pthread_mutex_init(&r->lock, NULL);
    gate_init(&r->g);
    for (int i = 0; i < 16; i++)
        r->c[i] = (counted){.item.work = count_work, .runs = &r->runs, .id = i, .order = r->order,
                            .pos = &r->pos, .lock = &r->lock};
    r->c[0].gate = &r->g;
}

/* One worker, capacity 3: a blocker runs, 3 wait; a batch of 2 is refused whole. */
static void test_bounds_and_fifo(void)
{
    rig r;
    pool *p;
    CHECK(pool_create(1, 3, &p) == 0);
    rig_init(&r, p);
    CHECK(pool_submit(p, &r.c[0].item) == 0);
    gate_wait_started(&r.g); /* c[0] is running */
    pool_item *three[3] = {&r.c[1].item, &r.c[2].item, &r.c[3].item};
    CHECK(pool_submit_batch(p, three, 3) == 0);
    pool_item *two[2] = {&r.c[4].item, &r.c[5].item};
    CHECK(pool_submit_batch(p, two, 2) == -EAGAIN);
    pool_item *four[4] = {&r.c[4].item, &r.c[5].item, &r.c[6].item, &r.c[7].item};
    CHECK(pool_submit_batch(p, four, 4) == -EINVAL); /* can never fit */
    CHECK(pool_wait_idle(p, 0) == -ETIMEDOUT);
    gate_open(&r.g);
    CHECK(pool_wait_idle(p, 5000) == 0);
    CHECK(atomic_load(&r.runs) == 4);
    CHECK(r.pos == 4 && r.order[0] == 0 && r.order[1] == 1 && r.order[2] == 2 && r.order[3] == 3);
    pool_stats st;
    pool_get_stats(p, &st);
    CHECK(st.rejected == 1);
    pool_shutdown(p);
    CHECK(pool_submit(p, &r.c[4].item) == -EPIPE);
    pool_destroy(p);
    pool_destroy(NULL);
}

/* One worker held by a blocker: a heavy client queues three batches, then
 * a light one queues one; fair order runs the light one first, not after
 * all three (FIFO would).  A client over its cap is refused. */
static void test_fair_order_and_caps(void)
{
    rig r;
    pool *p;
    CHECK(pool_create(1, 16, &p) == 0);
    rig_init(&r, p);
    pool_set_client_cap(p, 3);
    pool_batch_opts heavy = {.client = "10.0.0.1", .cost = 100 << 20};
    pool_batch_opts light = {.client = "10.0.0.2", .cost = 1 << 10};
    pool_item *blk = &r.c[0].item;
    CHECK(pool_submit_fair(p, &heavy, &blk, 1) == 0);
    gate_wait_started(&r.g);
    for (int i = 1; i <= 3; i++) {
        pool_item *it = &r.c[i].item;
        CHECK(pool_submit_fair(p, &heavy, &it, 1) == 0);
    }
    pool_item *over = &r.c[4].item;
    CHECK(pool_submit_fair(p, &heavy, &over, 1) == -EDQUOT); /* 3 waiting already */
    pool_item *li = &r.c[5].item;
    CHECK(pool_submit_fair(p, &light, &li, 1) == 0);
    pool_stats st;
    pool_get_stats(p, &st);
    CHECK(st.waiting_batches == 4 && st.queued == 4 && st.busy == 1);
    gate_open(&r.g);
    CHECK(pool_wait_idle(p, 5000) == 0);
    CHECK(r.pos == 5);
    /* 0 was running.  Heavy has the turn (it joined first), but its 1 MiB
     * quantum does not cover 100 MiB, so the turn passes to light, whose
     * 1 KiB fits: 5 runs before every waiting heavy batch (FIFO: 1 2 3 5). */
    CHECK(r.order[0] == 0 && r.order[1] == 5 && r.order[2] == 1 && r.order[3] == 2 &&
          r.order[4] == 3);
    pool_destroy(p);
}

/* pool_withdraw: a batch still waiting leaves the queue and never runs;
 * one running (or done) is not withdrawn; another client's key finds
 * nothing.  pool_replace_waiting: a waiting batch's place goes to another. */
static void test_withdraw(void)
{
    rig r;
    pool *p;
    CHECK(pool_create(1, 16, &p) == 0);
    rig_init(&r, p);
    pool_batch_opts a = {.client = "10.0.0.1"}, b = {.client = "10.0.0.2"};
    pool_item *blk = &r.c[0].item;
    CHECK(pool_submit_fair(p, &a, &blk, 1) == 0);
    gate_wait_started(&r.g);
    pool_item *two[2] = {&r.c[1].item, &r.c[2].item}, *one = &r.c[3].item;
    CHECK(pool_submit_fair(p, &a, two, 2) == 0 && pool_submit_fair(p, &b, &one, 1) == 0);
    CHECK(pool_withdraw(p, "10.0.0.1", &r.c[0].item) == 0); /* running */
    CHECK(pool_withdraw(p, "10.0.0.2", &r.c[1].item) == 0); /* not that client's */
    CHECK(pool_withdraw(p, "10.0.0.1", &r.c[2].item) == 0); /* not a batch's first item */
    CHECK(pool_withdraw(p, "10.0.0.1", &r.c[1].item) == 1);
    pool_stats st;
    pool_get_stats(p, &st);
    CHECK(st.queued == 1 && st.waiting_batches == 1);
    /* a's next batch takes the place of b's waiting one: it runs where
     * b's would have, before a's batch queued after it */
    pool_item *four = &r.c[4].item, *five[2] = {&r.c[5].item, &r.c[6].item}, *seven = &r.c[7].item;
    CHECK(pool_submit_fair(p, &a, &four, 1) == 0);
    CHECK(pool_replace_waiting(p, &r.c[0].item, &b, five, 2) == 0); /* running: nothing changed */
    CHECK(pool_replace_waiting(p, &r.c[3].item, &b, five, 2) == 1);
    CHECK(pool_replace_waiting(p, &r.c[3].item, &b, &seven, 1) == 0); /* 3 waits no more */
    pool_get_stats(p, &st);
    CHECK(st.queued == 3 && st.waiting_batches == 2);
    gate_open(&r.g);
    CHECK(pool_wait_idle(p, 5000) == 0);
    /* 1, 2 (withdrawn) and 3 (replaced) never ran; b's turn came first */
    CHECK(r.pos == 4 && r.order[0] == 0 && r.order[1] == 5 && r.order[2] == 6 && r.order[3] == 4);
    CHECK(pool_withdraw(p, "10.0.0.2", &r.c[5].item) == 0); /* done */
    pool_destroy(p);
}

/* Admission by cost: with a 100-byte budget, a batch of 60 waits while
 * 60 are held elsewhere, starts (reserved 60) once they come back; one of
 * 101 is refused at once; one whose deadline passes starts unreserved. */
static void test_budget_admission(void)
{
    rig r;
    pool *p;
    budget *b = budget_create(100);
    CHECK(pool_create(2, 16, &p) == 0);
    pool_attach_budget(p, b);
    rig_init(&r, p);
    r.c[0].gate = NULL;
    CHECK(budget_try_reserve(b, 60) == 0); /* held by "a response being sent" */
    pool_batch_opts o = {.client = "a", .cost = 60};
    pool_item *it = &r.c[1].item;
    CHECK(pool_submit_fair(p, &o, &it, 1) == 0);
    pool_batch_opts huge = {.client = "a", .cost = 101};
    pool_item *h = &r.c[2].item;
    CHECK(pool_submit_fair(p, &huge, &h, 1) == -E2BIG);
    CHECK(pool_wait_idle(p, 0) == -ETIMEDOUT); /* waiting for the budget */
    budget_release(b, 60);
    CHECK(pool_wait_idle(p, 5000) == 0);
    CHECK(r.c[1].reserved_seen == 60 && budget_used(b) == 60);
    budget_release(b, 60); /* the caller releases what was reserved for it */

    /* full budget and a deadline already reached: starts at once, unreserved */
    CHECK(budget_try_reserve(b, 100) == 0);
    pool_batch_opts late = {.client = "a", .cost = 10, .deadline = clock_mono_s()};
    it = &r.c[3].item;
    CHECK(pool_submit_fair(p, &late, &it, 1) == 0);
    CHECK(pool_wait_idle(p, 5000) == 0);
    CHECK(atomic_load(&r.runs) == 2 && r.c[3].reserved_seen == 0);
    budget_release(b, 100);
    pool_destroy(p);
    CHECK(budget_destroy(b) == 0);
}

/* A long item: calls pool_yield until `other` has run, at most limit_s. */
typedef struct yielder {
    pool_item item;
    pool *p;
    atomic_int *other_ran;
    double limit_s;
    int saw_other; /* other_ran was set when it returned */
    atomic_int finished;
} yielder;

static void yield_work(pool_item *it)
{
    yielder *y = (yielder *)it;
    const double until = clock_mono_s() + y->limit_s;
    while (!atomic_load(y->other_ran) && clock_mono_s() < until) {
        pool_yield(y->p);
        sched_yield(); /* a step of the model it stands for */
    }
    y->saw_other = atomic_load(y->other_ran);
    atomic_store(&y->finished, 1);
}

typedef struct flagger {
    pool_item item;
    atomic_int *flag;
} flagger;

static void flag_work(pool_item *it)
{
    atomic_store(((flagger *)it)->flag, 1);
}

/* One worker: a's long item yields to b's waiting one (run in its place,
 * before a's ends); never to more of a's own; nor to b's when its cost
 * does not fit the budget now (it runs after, reserved). */
static void test_preemption(void)
{
    static const struct { const char *client; size_t cost; int in_place; } cases[] = {
        {"b", 0, 1}, {"a", 0, 0}, {"b", 500, 0}, {"b", 300, 1}};
    for (size_t k = 0; k < sizeof cases / sizeof cases[0]; k++) {
        pool *p;
        CHECK(pool_create(1, 8, &p) == 0);
        budget *b = budget_create(1000);
        pool_attach_budget(p, b);
        CHECK(budget_try_reserve(b, 600) == 0); /* held elsewhere: 400 left */
        atomic_int ran = 0;
        yielder y = {.item.work = yield_work, .p = p, .other_ran = &ran,
                     .limit_s = cases[k].in_place ? 30 : 0.3}; /* 30 s: a hang detector */
        flagger f = {.item.work = flag_work, .flag = &ran};
        const pool_batch_opts oa = {.client = "a"}, ob = {.client = cases[k].client, .cost = cases[k].cost};
        pool_item *ya = &y.item, *fb = &f.item;
        CHECK(pool_submit_fair(p, &oa, &ya, 1) == 0);
        CHECK(pool_submit_fair(p, &ob, &fb, 1) == 0);
        if (cases[k].cost > 400) { /* once a has given up waiting, b fits */
            while (!atomic_load(&y.finished))
                sched_yield();
            budget_release(b, 600);
        }
        CHECK(pool_wait_idle(p, 60000) == 0);
        pool_stats st;
        pool_get_stats(p, &st);
        CHECK(y.saw_other == cases[k].in_place);
        CHECK(st.preemptions == (unsigned long long)cases[k].in_place);
        CHECK(atomic_load(&ran) == 1 && st.completed == 2);
        if (fb->reserved)
            budget_release(b, fb->reserved);
        pool_destroy(p);
        if (cases[k].cost <= 400)
            budget_release(b, 600);
        CHECK(budget_destroy(b) == 0);
    }
}

int main(void)
{
    test_many_submitters();
    test_bounds_and_fifo();
    test_fair_order_and_caps();
    test_withdraw();
    test_budget_admission();
    test_preemption();
    return check_summary("test_pool");
}
