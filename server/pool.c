/* pool.c - see pool.h for the threads, the lock rule and ownership. */
#include "pool.h"

#include <errno.h>
#include <pthread.h>
#include <stdlib.h>
#include <time.h>

struct pool {
    pthread_mutex_t lock;
    pthread_cond_t has_work; /* signalled when an item is queued or on shutdown */
    pthread_cond_t idle;     /* broadcast when queued + busy reaches 0 */
    pool_item *head, *tail;
    size_t queued, busy, capacity, nthreads;
    unsigned long long completed, rejected;
    int stopping;
    pthread_t *threads;
};

static void *worker_main(void *arg)
{
    pool *p = arg;
    pthread_mutex_lock(&p->lock);
    for (;;) {
        while (!p->head && !p->stopping)
            pthread_cond_wait(&p->has_work, &p->lock);
        if (!p->head) /* stopping and drained */
            break;
        pool_item *it = p->head;
        p->head = it->next;
        if (!p->head)
            p->tail = NULL;
        p->queued--;
        p->busy++;
        pthread_mutex_unlock(&p->lock);

        it->work(it); /* no lock held; `it` may be freed by now */

        pthread_mutex_lock(&p->lock);
        p->busy--;
        p->completed++;
        if (p->busy == 0 && p->queued == 0)
            pthread_cond_broadcast(&p->idle);
    }
    pthread_mutex_unlock(&p->lock);
    return NULL;
}

int pool_create(size_t workers, size_t capacity, pool **out)
{
    *out = NULL;
    if (workers == 0 || capacity == 0)
        return -EINVAL;
    pool *p = calloc(1, sizeof *p);
    if (!p)
        return -ENOMEM;
    p->threads = calloc(workers, sizeof *p->threads);
    if (!p->threads) {
        free(p);
        return -ENOMEM;
    }
    p->capacity = capacity;
    pthread_mutex_init(&p->lock, NULL);
    pthread_cond_init(&p->has_work, NULL);
    pthread_cond_init(&p->idle, NULL);
    for (size_t i = 0; i < workers; i++) {
        int rc = pthread_create(&p->threads[i], NULL, worker_main, p);
        if (rc != 0) {
            p->nthreads = i;
            pool_destroy(p);
            return -rc;
        }
    }
    p->nthreads = workers;
    *out = p;
    return 0;
}

int pool_submit_batch(pool *p, pool_item **items, size_t n)
{
    if (n == 0 || n > p->capacity)
        return -EINVAL;
    pthread_mutex_lock(&p->lock);
    int rc = 0;
    if (p->stopping) {
        rc = -EPIPE;
    } else if (p->capacity - p->queued < n) {
        p->rejected++;
        rc = -EAGAIN;
    } else {
        for (size_t i = 0; i < n; i++) {
            items[i]->next = NULL;
            if (p->tail)
                p->tail->next = items[i];
            else
                p->head = items[i];
            p->tail = items[i];
        }
        p->queued += n;
        if (n == 1)
            pthread_cond_signal(&p->has_work);
        else
            pthread_cond_broadcast(&p->has_work);
    }
    pthread_mutex_unlock(&p->lock);
    return rc;
}

int pool_submit(pool *p, pool_item *item)
{
    return pool_submit_batch(p, &item, 1);
}

void pool_shutdown(pool *p)
{
    pthread_mutex_lock(&p->lock);
    p->stopping = 1;
    pthread_cond_broadcast(&p->has_work);
    pthread_mutex_unlock(&p->lock);
}

int pool_wait_idle(pool *p, long timeout_ms)
{
    struct timespec until;
    clock_gettime(CLOCK_REALTIME, &until);
    if (timeout_ms >= 0) {
        until.tv_sec += timeout_ms / 1000;
        until.tv_nsec += (timeout_ms % 1000) * 1000000L;
        if (until.tv_nsec >= 1000000000L) {
            until.tv_sec++;
            until.tv_nsec -= 1000000000L;
        }
    }
    int rc = 0;
    pthread_mutex_lock(&p->lock);
    while (p->queued + p->busy > 0) {
        if (timeout_ms < 0) {
            pthread_cond_wait(&p->idle, &p->lock);
        } else if (pthread_cond_timedwait(&p->idle, &p->lock, &until) == ETIMEDOUT) {
            rc = p->queued + p->busy > 0 ? -ETIMEDOUT : 0;
            break;
        }
    }
    pthread_mutex_unlock(&p->lock);
    return rc;
}

void pool_get_stats(pool *p, pool_stats *st)
{
    pthread_mutex_lock(&p->lock);
    st->workers = p->nthreads;
    st->capacity = p->capacity;
    st->queued = p->queued;
    st->busy = p->busy;
    st->completed = p->completed;
    st->rejected = p->rejected;
    pthread_mutex_unlock(&p->lock);
}

void pool_destroy(pool *p)
{
    if (!p)
        return;
    pool_shutdown(p);
    for (size_t i = 0; i < p->nthreads; i++)
        pthread_join(p->threads[i], NULL);
    pthread_cond_destroy(&p->idle);
    pthread_cond_destroy(&p->has_work);
    pthread_mutex_destroy(&p->lock);
    free(p->threads);
    free(p);
}
