/* redis_dispatch.c - the dispatcher thread of Redis jobs: reads points
 * from the queued jobs' streams in turn while the window has room, runs
 * them on the pool, writes their cells back, claims idle ones, and watches
 * the jobs' status.  See redis_jobs.h for the design, threads and lock
 * rule. */
#include "redis_jobs_internal.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "base/clock.h"
#include "base/thread_name.h"

#define POLL_S 0.25       /* active set re-read: a cancel stops points, a new job starts, within this */
#define IDLE_MS 200       /* holding nothing: XREAD BLOCK for a new job (below the 1 s timeout) */
#define CACHE_IDLE_S 10.0 /* a job with no points here is forgotten after this */
#define WRITE_MAX REDIS_WRITE_MAX
#define WRITE_WAIT_S 0.02 /* a computed point waits this long at most for others to be written with */
#define RETRY_S 0.2       /* after Redis refused a write-back (or went away) */

/* ---- the job cache ---- */

static void rjob_free(rjob *j)
{
    sweep_free(&j->sw);
    free(j);
}

/* Reads job id from Redis and decodes its spec.  NULL: no answer (the
 * connection is down) or out of memory; an unknown or ended job comes back
 * with ended set. */
static rjob *rjob_load(redis_jobs *r, const char *id)
{
    char hash[RK_KEY_MAX];
    redis_job_key(hash, "job", id);
    redisReply *h = redis_conn_cmd(&r->disp, "HMGET %s status spec client deadline", hash);
    if (!h)
        return NULL;
    rjob *j = calloc(1, sizeof *j);
    if (!j || !redis_reply_is(h, REDIS_REPLY_ARRAY) || h->elements != 4) {
        freeReplyObject(h);
        free(j);
        return NULL;
    }
    snprintf(j->id, sizeof j->id, "%s", id);
    redis_job_key(j->stream, "points", id);
    snprintf(j->claim_cursor, sizeof j->claim_cursor, "0-0");
    atomic_init(&j->cancel, 0);
    const redisReply *st = h->element[0], *spec = h->element[1], *cl = h->element[2];
    j->ended = !redis_reply_is(st, REDIS_REPLY_STRING) || strcmp(st->str, "queued") != 0;
    if (!j->ended) {
        snprintf(j->points_key, sizeof j->points_key, "%.*s sweeps", FQ_KEY_MAX - 7,
                 redis_reply_is(cl, REDIS_REPLY_STRING) ? cl->str : "");
        j->deadline = redis_reply_is(h->element[3], REDIS_REPLY_STRING) ? strtod(h->element[3]->str, NULL) : 0;
        api_error e;
        if (!redis_reply_is(spec, REDIS_REPLY_STRING) ||
            sweep_decode_trusted(spec->str, spec->len, &r->cfg.limits, r->cfg.max_points, &j->sw, &e) != 0) {
            if (!redis_reply_is(spec, REDIS_REPLY_STRING))
                api_error_set(&e, 500, "internal", NULL, "the job's record in Redis has no spec");
            if (redis_job_end(&r->disp, &r->cfg, id, "failed", &e) == 1)
                atomic_fetch_add(&r->failed_jobs, 1);
            j->ended = 1;
        } else {
            j->sw.cancel = &j->cancel;
        }
    }
    freeReplyObject(h);
    j->next = r->cache;
    r->cache = j;
    return j;
}

static rjob *rjob_get(redis_jobs *r, const char *id)
{
    for (rjob *j = r->cache; j; j = j->next)
        if (strcmp(j->id, id) == 0)
            return j;
    return rjob_load(r, id);
}

/* Ends j `failed` in Redis (once, cluster-wide) and stops its points here.
 * -ENOTCONN when Redis could not be told (no answer, or an error reply):
 * then nothing changes here and the caller keeps its point or stream
 * entry, so the end is tried again (acknowledging the entry regardless
 * left a job "running" in Redis with a point that would never be written). */
static int fail_job(redis_jobs *r, rjob *j, const api_error *e)
{
    const int rc = redis_job_end(&r->disp, &r->cfg, j->id, "failed", e);
    if (rc < 0) /* -ENOTCONN, or an error reply (-EAGAIN): not recorded */
        return -ENOTCONN;
    if (rc == 1)
        atomic_fetch_add(&r->failed_jobs, 1);
    j->ended = 1;
    atomic_store(&j->cancel, 1);
    return 0;
}

/* ---- points ---- */

static void point_work(pool_item *item)
{
    rpoint *p = (rpoint *)item;
    redis_jobs *r = p->r;
    p->rc = sweep_run_point(&p->job->sw, p->k, &p->err);
    ms_mutex_lock(&r->lock);
    r->in_pool--;
    p->next = r->done;
    r->done = p;
    pthread_cond_signal(&r->wake);
    ms_mutex_unlock(&r->lock);
}

/* Hands p to the pool; 0, or the pool's refusal (p is then the caller's). */
static int submit_point(redis_jobs *r, rpoint *p)
{
    ms_mutex_lock(&r->lock);
    r->in_pool++;
    ms_mutex_unlock(&r->lock);
    const pool_batch_opts opts = {.client = p->job->points_key};
    pool_item *item = &p->item;
    int rc = pool_submit_fair(r->workers, &opts, &item, 1);
    if (rc != 0) {
        ms_mutex_lock(&r->lock);
        r->in_pool--;
        ms_mutex_unlock(&r->lock);
    }
    return rc;
}

static void untake(redis_jobs *r, rpoint *p)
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
static int ack_only(redis_jobs *r, const rjob *j, const char *entry)
{
    const char *argv[] = {"EVAL", ACK_LUA, "1", j->stream, entry};
    redisReply *rep = redis_conn_argv(&r->disp, 5, argv, NULL);
    if (!rep)
        return -ENOTCONN;
    freeReplyObject(rep);
    return 0;
}

/* Entry `entry` (point k) of j's stream, delivered `deliveries` times: run
 * it, or drop it (acknowledged) when j has ended.  -ENOTCONN if Redis went
 * away (the entry stays pending and comes back). */
static int take_entry(redis_jobs *r, rjob *j, const char *entry, size_t k, long long deliveries)
{
    j->last_used = clock_mono_s();
    j->touched = 1;
    api_error e;
    if (!j->ended && deliveries > REDIS_MAX_DELIVERIES) {
        api_error_set(&e, 500, "point_lost", NULL,
                      "point %zu was taken %lld times by replicas that stopped before finishing it", k,
                      deliveries);
        if (fail_job(r, j, &e) != 0)
            return -ENOTCONN;
    } else if (!j->ended && redis_wall_s() > j->deadline) {
        api_error_set(&e, 504, "deadline_exceeded", NULL, "the sweep ran longer than its limit of %g s",
                      r->cfg.deadline_s);
        if (fail_job(r, j, &e) != 0)
            return -ENOTCONN;
    }
    if (j->ended || k >= j->sw.points) {
        atomic_fetch_add(&r->skipped, 1);
        return ack_only(r, j, entry);
    }
    rpoint *p = calloc(1, sizeof *p);
    if (!p)
        return -ENOMEM; /* stays pending: claimed again later */
    p->item.work = point_work;
    p->r = r;
    p->job = j;
    p->k = k;
    snprintf(p->entry, sizeof p->entry, "%s", entry);
    p->next_taken = r->taken;
    r->taken = p;
    j->inflight++;
    r->held++;
    if (submit_point(r, p) != 0) {
        p->next = r->waiting;
        r->waiting = p;
    }
    return 0;
}

/* How often the group has handed out this entry (XPENDING); 1 if unknown. */
static long long delivery_count(redis_jobs *r, const rjob *j, const char *entry)
{
    redisReply *rep = redis_conn_cmd(&r->disp, "XPENDING %s %s %s %s 1", j->stream, RK_GROUP, entry, entry);
    long long n = 1;
    if (redis_reply_is(rep, REDIS_REPLY_ARRAY) && rep->elements == 1 &&
        redis_reply_is(rep->element[0], REDIS_REPLY_ARRAY) && rep->element[0]->elements == 4)
        n = redis_reply_ll(rep->element[0]->element[3], 1);
    if (rep)
        freeReplyObject(rep);
    return n;
}

/* Walks entries [id, [field, value...]] of an XREADGROUP/XAUTOCLAIM reply
 * from j's stream; returns how many the reply held (taken, or dropped as
 * their job had ended), or -ENOTCONN. */
static int take_entries(redis_jobs *r, rjob *j, const redisReply *entries, int claimed)
{
    if (!redis_reply_is(entries, REDIS_REPLY_ARRAY))
        return 0;
    for (size_t i = 0; i < entries->elements; i++) {
        const redisReply *e = entries->element[i];
        if (!redis_reply_is(e, REDIS_REPLY_ARRAY) || e->elements != 2 ||
            !redis_reply_is(e->element[0], REDIS_REPLY_STRING))
            continue; /* deleted meanwhile */
        const redisReply *f = e->element[1];
        const char *id = NULL;
        long long k = -1;
        for (size_t n = 0; redis_reply_is(f, REDIS_REPLY_ARRAY) && n + 1 < f->elements; n += 2) {
            const redisReply *name = f->element[n], *val = f->element[n + 1];
            if (!redis_reply_is(name, REDIS_REPLY_STRING) || !redis_reply_is(val, REDIS_REPLY_STRING))
                continue;
            if (strcmp(name->str, "j") == 0 && val->len == SWEEP_JOB_ID_LEN)
                id = val->str;
            else if (strcmp(name->str, "k") == 0)
                k = redis_reply_ll(val, -1);
        }
        int rc;
        if (!id || k < 0 || strcmp(id, j->id) != 0)
            rc = ack_only(r, j, e->element[0]->str); /* not ours: never parseable */
        else
            rc = take_entry(r, j, e->element[0]->str, (size_t)k,
                            claimed ? delivery_count(r, j, e->element[0]->str) : 1);
        if (rc == -ENOTCONN)
            return rc;
    }
    return (int)entries->elements;
}

/* ---- writing back ---- */

static rjob *next_to_read(redis_jobs *r, size_t room, size_t *share);
static size_t room(const redis_jobs *r);
static int took_from(redis_jobs *r, rjob *j, const redisReply *xread);

/* Per point of a batch: its keys and the strings of its arguments. */
typedef struct cell_args {
    char hash[RK_KEY_MAX], cset[RK_KEY_MAX], seen[RK_KEY_MAX], off[24], k[24];
    double cells[DYN_MODEL_COUNT];
} cell_args;

static void cell_args_fill(cell_args *a, const rpoint *p, const char **keys, const char **argv, size_t *lens)
{
    const sweep *s = &p->job->sw;
    const size_t models = (size_t)(s->model_count - 1);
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
    rjob *next = atomic_load(&r->stopping) ? NULL : next_to_read(r, room(r) + n, &share);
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
        took_from(r, next, rep->element[n]); /* a lost connection here: the entries wait, as above */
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
        return ack_only(r, p->job, p->entry);
    }
    /* the first failure stops the sweep, as in memory; if Redis cannot be
     * told now, write_back keeps the point and settles it again later */
    if (fail_job(r, p->job, &p->err) != 0)
        return -ENOTCONN;
    atomic_fetch_add(&r->failed_points, 1);
    return ack_only(r, p->job, p->entry);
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
static int write_back(redis_jobs *r)
{
    for (rpoint *list = take_done(r), *p; (p = list);) {
        list = p->next;
        if (p->rc == 0) {
            written_push(r, p);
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
            untake(r, p);
        }
    }
    while (write_due(r)) {
        const size_t n = r->nwritten < WRITE_MAX ? r->nwritten : WRITE_MAX;
        if (write_cells(r, r->written, n) != 0) {
            r->retry_at = clock_mono_s() + RETRY_S;
            return -1;
        }
        for (size_t i = 0; i < n; i++)
            untake(r, written_pop(r));
    }
    return 0;
}

/* ---- watching ---- */

static int order_add(redis_jobs *r, rjob *j)
{
    if (r->norder == r->order_cap) {
        const size_t cap = r->order_cap ? 2 * r->order_cap : 16;
        rjob **o = realloc(r->order, cap * sizeof *o);
        if (!o)
            return -ENOMEM;
        r->order = o;
        r->order_cap = cap;
    }
    j->active = 1;
    j->drained = 0;
    r->order[r->norder++] = j;
    return 0;
}

/* Jobs here that left the active set ended elsewhere (done, cancelled,
 * failed, expired): their points here stop. */
static void stop_ended(redis_jobs *r)
{
    for (rjob *j = r->cache; j; j = j->next) {
        if (j->active || j->ended)
            continue;
        j->ended = 1;
        atomic_store(&j->cancel, 1);
        if (j->touched)
            atomic_fetch_add(&r->cancels_seen, 1); /* a job this replica was working on */
    }
}

/* Ends the jobs that ran past their deadline. */
static void fail_overdue(redis_jobs *r)
{
    api_error e;
    for (size_t i = 0; i < r->norder; i++) {
        rjob *j = r->order[i];
        if (j->ended || redis_wall_s() <= j->deadline)
            continue;
        api_error_set(&e, 504, "deadline_exceeded", NULL, "the sweep ran longer than its limit of %g s",
                      r->cfg.deadline_s);
        fail_job(r, j, &e);
    }
}

/* Ends the queued jobs whose stream Redis lost: they could never finish.
 * Whatever this replica thought of them (Redis still has them queued). */
static void fail_lost(redis_jobs *r, const redisReply *lost)
{
    api_error e;
    api_error_set(&e, 500, "point_lost", NULL, "the job's points are no longer in Redis");
    for (size_t i = 0; i < lost->elements; i++) {
        if (!redis_reply_is(lost->element[i], REDIS_REPLY_STRING) || lost->element[i]->len != SWEEP_JOB_ID_LEN)
            continue;
        rjob *j = rjob_get(r, lost->element[i]->str);
        if (j)
            fail_job(r, j, &e);
    }
}

/* Re-reads the queued jobs into r->order (every one of them loaded into
 * the cache), and stops what ended.  An error reply (e.g. LOADING while
 * Redis replays its AOF) says nothing about the jobs: the order stays. */
static int refresh_active(redis_jobs *r)
{
    const char *argv[] = {"EVAL", ACTIVE_LUA, "1", RK_ACTIVE};
    redisReply *rep = redis_conn_argv(&r->disp, 4, argv, NULL);
    if (!rep)
        return -ENOTCONN;
    if (!redis_reply_is(rep, REDIS_REPLY_ARRAY) || rep->elements != 2 ||
        !redis_reply_is(rep->element[0], REDIS_REPLY_ARRAY) || !redis_reply_is(rep->element[1], REDIS_REPLY_ARRAY)) {
        freeReplyObject(rep);
        return 0;
    }
    for (rjob *j = r->cache; j; j = j->next)
        j->active = 0;
    r->norder = 0;
    const redisReply *ok = rep->element[0];
    int rc = 0;
    for (size_t i = 0; i < ok->elements && rc == 0; i++) {
        if (!redis_reply_is(ok->element[i], REDIS_REPLY_STRING) || ok->element[i]->len != SWEEP_JOB_ID_LEN)
            continue;
        rjob *j = rjob_get(r, ok->element[i]->str);
        if (!j)
            rc = -ENOTCONN;
        else if (!j->ended)
            rc = order_add(r, j);
    }
    if (rc == 0) {
        fail_lost(r, rep->element[1]); /* first: stop_ended would take them for ended */
        stop_ended(r);
        fail_overdue(r);
    } else { /* a partial order would look like ended jobs: keep them all */
        for (rjob *j = r->cache; j; j = j->next)
            j->active = !j->ended;
    }
    freeReplyObject(rep);
    return rc;
}

/* Forgets jobs no longer queued with no points here for a while. */
static void prune_cache(redis_jobs *r)
{
    const double now = clock_mono_s();
    for (rjob **pp = &r->cache; *pp;) {
        rjob *j = *pp;
        if (!j->active && j->inflight == 0 && now - j->last_used > CACHE_IDLE_S) {
            *pp = j->next;
            rjob_free(j);
        } else {
            pp = &j->next;
        }
    }
}

/* Resets the idle time of every point held here (XCLAIM to ourselves,
 * JUSTID: the delivery count stays), so a long point is not taken over
 * while this replica is alive.  One call per job with points here. */
static void heartbeat(redis_jobs *r)
{
    enum { MAX_IDS = 256 };
    for (rjob *j = r->cache; j; j = j->next) {
        if (j->inflight == 0)
            continue;
        const char *argv[6 + MAX_IDS + 1] = {"XCLAIM", j->stream, RK_GROUP, r->cfg.replica, "0"};
        int argc = 5;
        for (rpoint *p = r->taken; p && argc < 5 + MAX_IDS; p = p->next_taken)
            if (p->job == j)
                argv[argc++] = p->entry;
        argv[argc++] = "JUSTID";
        redisReply *rep = redis_conn_argv(&r->disp, argc, argv, NULL);
        if (!rep)
            return;
        freeReplyObject(rep);
    }
}

/* ---- reading ---- */

static size_t room(const redis_jobs *r)
{
    return r->held < r->cfg.window ? r->cfg.window - r->held : 0;
}

/* An XREADGROUP or XAUTOCLAIM on j's stream found no stream or group: the
 * job ended meanwhile, or Redis lost it.  The next refresh tells which. */
static void stream_missing(redis_jobs *r, rjob *j)
{
    j->drained = 1;
    r->next_poll = 0;
}

static int is_nogroup(const redisReply *rep)
{
    return redis_reply_is(rep, REDIS_REPLY_ERROR) && strncmp(rep->str, "NOGROUP", 7) == 0;
}

/* Points of j idle longer than claim_after_s (their replica died or lost
 * Redis), taken over.  -ENOTCONN. */
static int claim_job(redis_jobs *r, rjob *j, size_t n)
{
    redisReply *rep = redis_conn_cmd(&r->disp, "XAUTOCLAIM %s %s %s %lld %s COUNT %lu", j->stream, RK_GROUP,
                                     r->cfg.replica, (long long)(r->cfg.claim_after_s * 1000), j->claim_cursor,
                                     (unsigned long)n);
    if (!rep)
        return -ENOTCONN;
    int rc = 0;
    if (redis_reply_is(rep, REDIS_REPLY_ARRAY) && rep->elements >= 2 &&
        redis_reply_is(rep->element[0], REDIS_REPLY_STRING)) {
        snprintf(j->claim_cursor, sizeof j->claim_cursor, "%s", rep->element[0]->str);
        const int taken = take_entries(r, j, rep->element[1], 1);
        if (taken > 0)
            atomic_fetch_add(&r->claimed, (unsigned long)taken);
        rc = taken < 0 ? taken : 0;
    } else if (is_nogroup(rep)) {
        stream_missing(r, j);
    }
    freeReplyObject(rep);
    return rc;
}

static int claim_idle(redis_jobs *r)
{
    for (size_t i = 0; i < r->norder && room(r) > 0; i++)
        if (!r->order[i]->ended && claim_job(r, r->order[i], room(r)) != 0)
            return -ENOTCONN;
    return 0;
}

/* What XREADGROUP on j's stream gave (directly or from CELLS_LUA): its
 * entries taken; none left marks j drained until the next refresh.
 * Returns how many, or -ENOTCONN. */
static int took_from(redis_jobs *r, rjob *j, const redisReply *xread)
{
    int taken = 0;
    if (redis_reply_is(xread, REDIS_REPLY_ARRAY) && xread->elements == 1) {
        const redisReply *stream = xread->element[0];
        if (redis_reply_is(stream, REDIS_REPLY_ARRAY) && stream->elements == 2)
            taken = take_entries(r, j, stream->element[1], 0);
    } else if (is_nogroup(xread)) {
        stream_missing(r, j);
    }
    if (taken == 0)
        j->drained = 1;
    return taken;
}

/* Up to n new points of j.  -ENOTCONN. */
static int read_job(redis_jobs *r, rjob *j, size_t n)
{
    redisReply *rep = redis_conn_cmd(&r->disp, "XREADGROUP GROUP %s %s COUNT %lu STREAMS %s >", RK_GROUP,
                                     r->cfg.replica, (unsigned long)n, j->stream);
    if (!rep)
        return -ENOTCONN;
    const int taken = took_from(r, j, rep);
    freeReplyObject(rep);
    return taken < 0 ? taken : 0;
}

/* The queued jobs take turns: the next one after the job read from last
 * that still has unread points, and its share of `room` (at most the
 * room); it becomes the one read from last.  NULL if none. */
static rjob *next_to_read(redis_jobs *r, size_t room, size_t *share)
{
    size_t live = 0, first = 0;
    for (size_t i = 0; i < r->norder; i++)
        live += !r->order[i]->ended && !r->order[i]->drained;
    if (live == 0 || room == 0)
        return NULL;
    while (first < r->norder && strcmp(r->order[first]->id, r->turn) <= 0)
        first++;
    for (size_t step = 0; step < r->norder; step++) {
        rjob *j = r->order[(first + step) % r->norder];
        if (j->ended || j->drained)
            continue;
        *share = (room + live - 1) / live;
        snprintf(r->turn, sizeof r->turn, "%s", j->id);
        return j;
    }
    return NULL;
}

/* New points, from the queued jobs in turn, so a job submitted behind a
 * large one starts at once and every job advances at about the same rate,
 * on every replica.  (Most reads ride on a finished point's write, in
 * CELLS_LUA; this fills what is left.)  Returns how many points were
 * taken, or -ENOTCONN. */
static int read_new(redis_jobs *r)
{
    const size_t held = r->held;
    for (size_t tries = 0; tries < r->norder && room(r) > 0; tries++) {
        size_t share = 0;
        rjob *j = next_to_read(r, room(r), &share);
        if (!j)
            break;
        if (read_job(r, j, share) != 0)
            return -ENOTCONN;
    }
    return (int)(r->held - held);
}

/* Points the pool refused (its queue was full), offered again. */
static void resubmit_waiting(redis_jobs *r)
{
    rpoint *list = r->waiting;
    r->waiting = NULL;
    while (list) {
        rpoint *p = list;
        list = p->next;
        if (submit_point(r, p) != 0) {
            p->next = r->waiting;
            r->waiting = p;
        }
    }
}

/* ---- the loop ---- */

/* Sleeps `s`, waking early only to stop: not on points coming back (they
 * wait in `done` while Redis cannot take them, and waking on them would
 * spin). */
static void pause_s(redis_jobs *r, double s)
{
    struct timespec until;
    clock_deadline_after_ms(&until, (long)(s * 1000));
    ms_mutex_lock(&r->lock);
    while (!atomic_load(&r->stopping) && ms_cond_timedwait(&r->wake, &r->lock, &until) == 0) {
    }
    ms_mutex_unlock(&r->lock);
}

/* With nothing held: waits up to IDLE_MS in Redis for a job submitted
 * anywhere (its points all queued), so every idle replica starts on it at
 * once.  -ENOTCONN. */
static int await_submitted(redis_jobs *r)
{
    redisReply *rep = redis_conn_cmd(&r->disp, "XREAD COUNT 100 BLOCK %d STREAMS " RK_SUBMITTED " %s", IDLE_MS,
                                     r->submitted_seen);
    if (!rep)
        return -ENOTCONN;
    if (redis_reply_is(rep, REDIS_REPLY_ERROR)) { /* e.g. LOADING: it answers at once, so wait here */
        freeReplyObject(rep);
        pause_s(r, IDLE_MS / 1000.0);
        return 0;
    }
    /* [[stream, [[id, fields]...]]]: the last id read */
    if (redis_reply_is(rep, REDIS_REPLY_ARRAY) && rep->elements == 1 && redis_reply_is(rep->element[0], REDIS_REPLY_ARRAY) &&
        rep->element[0]->elements == 2 && redis_reply_is(rep->element[0]->element[1], REDIS_REPLY_ARRAY) &&
        rep->element[0]->element[1]->elements > 0) {
        const redisReply *entries = rep->element[0]->element[1];
        const redisReply *last = entries->element[entries->elements - 1];
        if (redis_reply_is(last, REDIS_REPLY_ARRAY) && last->elements == 2 &&
            redis_reply_is(last->element[0], REDIS_REPLY_STRING))
            snprintf(r->submitted_seen, sizeof r->submitted_seen, "%s", last->element[0]->str);
        r->next_poll = 0;
    }
    freeReplyObject(rep);
    return 0;
}

/* Sleeps until a point comes back, a job is submitted here, or `ms` pass;
 * 1 if a job was submitted here (its points are read at once). */
static int wait_done(redis_jobs *r, long ms)
{
    struct timespec until;
    clock_deadline_after_ms(&until, ms);
    ms_mutex_lock(&r->lock);
    if (!r->done && !r->kick && !atomic_load(&r->stopping))
        ms_cond_timedwait(&r->wake, &r->lock, &until);
    const int kicked = r->kick;
    r->kick = 0;
    ms_mutex_unlock(&r->lock);
    return kicked;
}

static void periodic(redis_jobs *r)
{
    const double now = clock_mono_s();
    if (now >= r->next_poll) {
        if (refresh_active(r) != 0)
            return;
        prune_cache(r);
        r->next_poll = now + POLL_S;
    }
    if (now >= r->next_heartbeat) {
        heartbeat(r);
        r->next_heartbeat = now + r->cfg.claim_after_s / 3;
    }
    if (now >= r->next_claim) {
        claim_idle(r);
        r->next_claim = now + fmax(0.25, r->cfg.claim_after_s / 4);
    }
}
/* On stop: points still running are stopped, and left pending in Redis. */
static void stop_points(redis_jobs *r)
{
    for (rjob *j = r->cache; j; j = j->next)
        atomic_store(&j->cancel, 1);
    while (r->waiting) {
        rpoint *p = r->waiting;
        r->waiting = p->next;
        untake(r, p);
    }
}

static int pool_has_points(redis_jobs *r)
{
    ms_mutex_lock(&r->lock);
    const int any = r->in_pool > 0;
    ms_mutex_unlock(&r->lock);
    return any;
}

void *redis_dispatch_main(void *arg)
{
    thread_name_set("mecanum-redis");
    redis_jobs *r = arg;
    while (!atomic_load(&r->stopping)) {
        if (!redis_conn_ensure(&r->disp)) {
            pause_s(r, 0.2); /* finished points wait in `done` */
            continue;
        }
        if (write_back(r) != 0) {
            pause_s(r, RETRY_S);
            continue;
        }
        periodic(r);
        resubmit_waiting(r);
        if (read_new(r) != 0)
            continue;
        if (r->held == 0)
            await_submitted(r);
        else if (wait_done(r, r->written ? (long)(WRITE_WAIT_S * 1000) : 50))
            r->next_poll = 0; /* a job submitted here: into the order now */
    }
    stop_points(r);
    while (pool_has_points(r))
        wait_done(r, 50);
    if (redis_conn_ensure(&r->disp))
        write_back(r); /* what finished is kept; the rest stays pending */
    rpoint *left = take_done(r);
    while (r->written) /* not written: pending in Redis, for another replica */
        untake(r, written_pop(r));
    while (left) {
        rpoint *p = left;
        left = p->next;
        untake(r, p);
    }
    while (r->cache) {
        rjob *j = r->cache;
        r->cache = j->next;
        rjob_free(j);
    }
    return NULL;
}
