/* redis_writer.c - the dispatcher's writing back: the points the workers
 * hand back (the done list), computed ones written to Redis in batches and
 * acknowledged in the same call, failed ones settled, and a retry after
 * RETRY_S when Redis refused.  See redis_jobs.h for the design, threads
 * and lock rule. */
#include "redis_dispatch_internal.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "base/clock.h"

#define WRITE_MAX REDIS_WRITE_MAX

/* Done with p here: out of the taken list and the window. */
void redis_point_release(redis_jobs *r, rpoint *p)
{
    for (rpoint **pp = &r->taken; *pp; pp = &(*pp)->next_taken)
        if (*pp == p) {
            *pp = p->next_taken;
            break;
        }
    p->job->inflight--;
    p->job->last_used = clock_mono_s();
    r->held--;
    free(p);
}

/* 0 when acknowledged, -ENOTCONN. */
int redis_entry_ack(redis_jobs *r, const rjob *j, const char *entry)
{
    const char *argv[] = {"EVAL", ACK_LUA, "1", j->stream, entry};
    redisReply *rep = redis_conn_argv(&r->disp, 5, argv, NULL);
    if (!rep)
        return -ENOTCONN;
    freeReplyObject(rep);
    return 0;
}

/* Per point of a batch: its keys and the strings of its arguments. */
typedef struct cell_args {
    char hash[RK_KEY_MAX], cset[RK_KEY_MAX], seen[RK_KEY_MAX], off[24], k[24];
    double cells[2 * DYN_MODEL_COUNT]; /* sweep_slots: values, then error bars */
} cell_args;

static void cell_args_fill(cell_args *a, const rpoint *p, const char **keys, const char **argv, size_t *lens)
{
    const sweep *s = &p->job->sw;
    const size_t models = sweep_slots(s);
    for (size_t m = 0; m < models; m++)
        a->cells[m] = s->grid[m * s->points + p->k];
    redis_job_key(a->hash, "job", p->job->id);
    redis_job_key(a->cset, "cells", p->job->id);
    redis_job_key(a->seen, "seen", p->job->id);
    snprintf(a->off, sizeof a->off, "%zu", 8 * p->k * models);
    snprintf(a->k, sizeof a->k, "%zu", p->k);
    keys[0] = a->hash, keys[1] = a->cset, keys[2] = a->seen, keys[3] = p->job->stream;
    argv[0] = a->off, argv[1] = (const char *)a->cells, argv[2] = a->k, argv[3] = p->job->id, argv[4] = p->entry;
    for (int i = 0; i < 5; i++) /* the cells are binary: never strlen them */
        lens[i] = i == 1 ? 8 * models : strlen(argv[i]);
}

/* The counters for one point's code from CELLS_LUA. */
static void count_written(redis_jobs *r, const rpoint *p, const redisReply *code)
{
    if (redis_reply_is(code, REDIS_REPLY_INTEGER) && code->integer >= 0)
        atomic_fetch_add(&r->computed, 1);
    else if (redis_reply_is(code, REDIS_REPLY_INTEGER)) /* -1: the job ended while it ran */
        atomic_fetch_add(&r->skipped, 1);
    else if (redis_reply_is(code, REDIS_REPLY_ERROR))
        fprintf(stderr, "mecanum-server: redis: writing point %zu of %s: %s\n", p->k, p->job->id, code->str);
}

/* Up to WRITE_MAX computed points (a list through `next`): their cells,
 * each counted once, acknowledged, and with them the next points in turn
 * for the room they leave, all in one call.  -ENOTCONN or -EAGAIN (an
 * error reply) leaves them to retry (if the script ran nonetheless, the
 * entries it read wait in this consumer's pending list until claimed,
 * after claim_after_s). */
static int write_cells(redis_jobs *r, rpoint *list, size_t n)
{
    enum { HEAD = 4, AHEAD = 4 };
    cell_args args[WRITE_MAX];
    const char *argv[HEAD + 4 * WRITE_MAX + AHEAD + 5 * WRITE_MAX];
    size_t lens[sizeof argv / sizeof argv[0]];
    size_t share = 0;
    rjob *next = atomic_load(&r->stopping) ? NULL : redis_next_to_read(r, redis_window_room(r) + n, &share);
    char nkeys[16], count[24], ttl[24], now[32];
    snprintf(nkeys, sizeof nkeys, "%zu", 1 + 4 * n);
    snprintf(count, sizeof count, "%zu", next ? share : 0);
    snprintf(ttl, sizeof ttl, "%.0f", ceil(r->cfg.ttl_s));
    snprintf(now, sizeof now, "%.3f", redis_wall_s());
    const char **keys = argv + HEAD, **a = keys + 4 * n;
    argv[0] = "EVAL", argv[1] = CELLS_LUA, argv[2] = nkeys, argv[HEAD - 1] = next ? next->stream : list->job->stream;
    a[0] = count, a[1] = r->cfg.replica, a[2] = ttl, a[3] = now;
    size_t i = 0;
    for (const rpoint *p = list; i < n; p = p->next, i++)
        cell_args_fill(&args[i], p, keys + 4 * i, a + AHEAD + 5 * i, lens + (size_t)(a - argv) + AHEAD + 5 * i);
    const int argc = (int)(HEAD + 4 * n + AHEAD + 5 * n);
    for (int k = 0; k < (int)(a - argv) + AHEAD; k++)
        lens[k] = strlen(argv[k]);
    redisReply *rep = redis_conn_argv(&r->disp, argc, argv, lens);
    if (!rep)
        return -ENOTCONN;
    if (redis_reply_is(rep, REDIS_REPLY_ERROR)) { /* OOM, BUSY...: the points stay, tried again */
        fprintf(stderr, "mecanum-server: redis: writing %zu points: %s\n", n, rep->str);
        freeReplyObject(rep);
        return -EAGAIN;
    }
    const int arr = redis_reply_is(rep, REDIS_REPLY_ARRAY);
    i = 0;
    for (const rpoint *p = list; i < n; p = p->next, i++)
        count_written(r, p, arr && i < rep->elements ? rep->element[i] : rep);
    if (next && arr && rep->elements == n + 1)
        redis_take_read_reply(r, next, rep->element[n]); /* a lost connection here: the entries wait, as above */
    freeReplyObject(rep);
    return 0;
}

/* A point that did not compute: cancelled, or the first failure of its
 * job.  -ENOTCONN: keep it and retry. */
static int settle_failed(redis_jobs *r, rpoint *p)
{
    if (atomic_load(&p->job->cancel)) {
        if (!p->job->ended)
            return 0; /* stopped for shutdown: left pending for another replica */
        atomic_fetch_add(&r->skipped, 1);
        return redis_entry_ack(r, p->job, p->entry);
    }
    /* the first failure stops the sweep, as in memory; if Redis cannot be
     * told now, redis_write_back keeps the point and settles it again later */
    if (redis_job_fail(r, p->job, &p->err) != 0)
        return -ENOTCONN;
    atomic_fetch_add(&r->failed_points, 1);
    return redis_entry_ack(r, p->job, p->entry);
}

/* The points the workers handed back since last time. */
static rpoint *take_done(redis_jobs *r)
{
    ms_mutex_lock(&r->lock);
    rpoint *list = r->done;
    r->done = NULL;
    ms_mutex_unlock(&r->lock);
    return list;
}

/* `written`, oldest first: each point carries its own keys. */
static void written_push(redis_jobs *r, rpoint *p)
{
    p->done_at = clock_mono_s();
    p->next = NULL;
    if (r->written_tail)
        r->written_tail->next = p;
    else
        r->written = p;
    r->written_tail = p;
    r->nwritten++;
}

static rpoint *written_pop(redis_jobs *r)
{
    rpoint *p = r->written;
    r->written = p->next;
    if (!r->written)
        r->written_tail = NULL;
    r->nwritten--;
    return p;
}

/* Computed points wait in `written` to be written together: once there are
 * `batch` of them, once none is left in the pool (no other will come back
 * soon), once the oldest has waited WRITE_WAIT_S, or on stopping; never
 * before retry_at.  Fewer round trips per point is most of the Redis
 * path's cost (bench/README.md, section 7); the window (workers + batch)
 * keeps the workers busy meanwhile. */
static int write_due(redis_jobs *r)
{
    const double now = clock_mono_s();
    if (!r->written || now < r->retry_at)
        return 0;
    ms_mutex_lock(&r->lock);
    const int pool_empty = r->in_pool == 0;
    ms_mutex_unlock(&r->lock);
    return r->nwritten >= r->cfg.batch || pool_empty || atomic_load(&r->stopping) ||
           now - r->written->done_at >= WRITE_WAIT_S;
}

/* Settles the points the workers handed back and writes what is due.
 * -1 when Redis could not be told (gone, or refusing): what was not
 * settled is kept, and the caller waits RETRY_S before trying again. */
int redis_write_back(redis_jobs *r)
{
    for (rpoint *list = take_done(r), *p; (p = list);) {
        list = p->next;
        if (p->rc == 0) {
            written_push(r, p);
        } else if (atomic_load(&r->stopping) && atomic_load(&p->job->cancel) && !p->job->ended) {
            continue; /* stopped for shutdown: held (in `taken`) until handed back */
        } else if (settle_failed(r, p) == -ENOTCONN) {
            p->next = list; /* back for next time, in any order */
            ms_mutex_lock(&r->lock);
            rpoint *tail = p;
            while (tail->next)
                tail = tail->next;
            tail->next = r->done;
            r->done = p;
            ms_mutex_unlock(&r->lock);
            return -1;
        } else {
            redis_point_release(r, p);
        }
    }
    while (write_due(r)) {
        const size_t n = r->nwritten < WRITE_MAX ? r->nwritten : WRITE_MAX;
        if (write_cells(r, r->written, n) != 0) {
            r->retry_at = clock_mono_s() + RETRY_S;
            return -1;
        }
        for (size_t i = 0; i < n; i++)
            redis_point_release(r, written_pop(r));
    }
    return 0;
}

/* Hands back j's points held here in one call (REQUEUE_LUA).  -ENOTCONN
 * or -ENOMEM: those not handed back stay pending, for the claims. */
static int hand_back_job(redis_jobs *r, const rjob *j)
{
    const char **argv = malloc((5 + 2 * j->inflight) * sizeof *argv);
    char (*ks)[24] = malloc(j->inflight * sizeof *ks);
    int rc = argv && ks ? 0 : -ENOMEM;
    size_t n = 0;
    for (const rpoint *p = r->taken; rc == 0 && p && n < j->inflight; p = p->next_taken) {
        if (p->job != j)
            continue;
        snprintf(ks[n], sizeof ks[n], "%zu", p->k);
        argv[5 + 2 * n] = p->entry;
        argv[6 + 2 * n] = ks[n];
        n++;
    }
    if (rc == 0 && n > 0) {
        argv[0] = "EVAL", argv[1] = REQUEUE_LUA, argv[2] = "1", argv[3] = j->stream, argv[4] = j->id;
        redisReply *rep = redis_conn_argv(&r->disp, (int)(5 + 2 * n), argv, NULL);
        rc = rep ? 0 : -ENOTCONN;
        if (redis_reply_is(rep, REDIS_REPLY_INTEGER) && rep->integer > 0)
            atomic_fetch_add(&r->handed_back, (unsigned long)rep->integer);
        if (rep)
            freeReplyObject(rep);
    }
    free(argv);
    free(ks);
    return rc;
}

void redis_hand_back(redis_jobs *r)
{
    for (rjob *j = r->cache; j; j = j->next)
        if (j->inflight > 0 && !j->ended && hand_back_job(r, j) != 0)
            return;
}

/* On stop: every point still held is let go (handed back first, if Redis
 * answered: redis_hand_back), whichever list it was on. */
void redis_release_unwritten(redis_jobs *r)
{
    (void)take_done(r); /* each of them is in `taken` too */
    r->written = r->written_tail = NULL;
    r->nwritten = 0;
    r->waiting = NULL;
    while (r->taken)
        redis_point_release(r, r->taken);
}
