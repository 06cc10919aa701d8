/*
 * The worker pool: every submitted item runs exactly once, batches are
 * all-or-nothing against the queue bound, FIFO order on one worker, idle
 * waiting, shutdown refusing new work.  Meant to run under TSan too.
 */
#include <errno.h>
#include <pthread.h>
#include <stdatomic.h>
#include <stdlib.h>
#include <unistd.h>

#include "check.h"
#include "pool.h"

typedef struct counted {
    pool_item item;
    atomic_int *runs;
    int id, *order, *pos;
    pthread_mutex_t *lock;
    int sleep_us;
} counted;

static void count_work(pool_item *it)
{
    counted *c = (counted *)it;
    if (c->sleep_us)
        usleep((useconds_t)c->sleep_us);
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
            usleep(50);
        s->accepted++;
    }
    return NULL;
}

int main(void)
{
    pool *p = NULL;
    CHECK(pool_create(0, 4, &p) == -EINVAL && p == NULL);
    CHECK(pool_create(4, 16, &p) == 0);
    atomic_int runs;
    atomic_init(&runs, 0);
    submitter subs[4];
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
    pool_destroy(p);

    /* one worker, capacity 3: a blocker runs, 3 wait; a batch of 2 is refused whole */
    CHECK(pool_create(1, 3, &p) == 0);
    atomic_init(&runs, 0);
    int order[8], pos = 0;
    pthread_mutex_t lock = PTHREAD_MUTEX_INITIALIZER;
    counted c[8];
    for (int i = 0; i < 8; i++)
        c[i] = (counted){.item.work = count_work, .runs = &runs, .id = i, .order = order, .pos = &pos,
                         .lock = &lock, .sleep_us = i == 0 ? 200000 : 0};
    CHECK(pool_submit(p, &c[0].item) == 0);
    usleep(50000); /* c[0] is running */
    pool_item *three[3] = {&c[1].item, &c[2].item, &c[3].item};
    CHECK(pool_submit_batch(p, three, 3) == 0);
    pool_item *two[2] = {&c[4].item, &c[5].item};
    CHECK(pool_submit_batch(p, two, 2) == -EAGAIN);
    pool_item *four[4] = {&c[4].item, &c[5].item, &c[6].item, &c[7].item};
    CHECK(pool_submit_batch(p, four, 4) == -EINVAL); /* can never fit */
    CHECK(pool_wait_idle(p, 0) == -ETIMEDOUT);
    CHECK(pool_wait_idle(p, 5000) == 0);
    CHECK(atomic_load(&runs) == 4);
    CHECK(pos == 4 && order[0] == 0 && order[1] == 1 && order[2] == 2 && order[3] == 3);
    pool_get_stats(p, &st);
    CHECK(st.rejected == 1);
    pool_shutdown(p);
    CHECK(pool_submit(p, &c[4].item) == -EPIPE);
    pool_destroy(p);
    pool_destroy(NULL);
    return check_summary("test_pool");
}
