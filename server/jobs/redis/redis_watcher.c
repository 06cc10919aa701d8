/* redis_watcher.c - the dispatcher's periodic work: the cache of the jobs
 * this replica knows of, refreshed from the active set every POLL_S (jobs
 * that ended elsewhere stopped, overdue and lost ones failed, idle ones
 * forgotten), the heartbeat on the points held here, and the timer of the
 * claims.  See redis_jobs.h for the design, threads and lock rule. */
#include "redis_dispatch_internal.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "base/clock.h"

#define POLL_S 0.25       /* active set re-read: a cancel stops points, a new job starts, within this */
#define CACHE_IDLE_S 10.0 /* a job with no points here is forgotten after this */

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
            j->sw.yield = pool_yield; /* a job's points cannot hold every worker (pool.h) */
            j->sw.yield_ctx = r->workers;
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
int redis_job_fail(redis_jobs *r, rjob *j, const api_error *e)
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
        redis_job_fail(r, j, &e);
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
            redis_job_fail(r, j, &e);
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

/* A refresh that failed (Redis gone, or out of memory) leaves the rest to
 * the next turn of the loop, which retries it. */
void redis_watch(redis_jobs *r)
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
        redis_claim_idle(r);
        r->next_claim = now + fmax(0.25, r->cfg.claim_after_s / 4);
    }
}

/* On stop, once no point is held: every cached job freed. */
void redis_cache_clear(redis_jobs *r)
{
    while (r->cache) {
        rjob *j = r->cache;
        r->cache = j->next;
        rjob_free(j);
    }
}
