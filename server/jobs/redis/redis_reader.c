/* redis_reader.c - the dispatcher's reading of points: new ones from the
 * queued jobs' streams in turn while the window has room (XREADGROUP),
 * idle ones of dead replicas (XAUTOCLAIM, with their delivery count), the
 * idle wait on `submitted`, and each point's handoff to the pool.  See
 * redis_jobs.h for the design, threads and lock rule. */
#include "redis_dispatch_internal.h"

#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "base/clock.h"

#define IDLE_MS 200       /* holding nothing: XREAD BLOCK for a new job (below the 1 s timeout) */

static void point_work(pool_item *item)
{
    rpoint *p = (rpoint *)item;
    redis_jobs *r = p->r;
    p->rc = sweep_run_point(&p->job->sw, p->k, &p->err);
    if (item->reserved) /* its results are gone: only the cells, written back, stay */
        budget_release(pool_budget(r->workers), item->reserved);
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
    const pool_batch_opts opts = {.client = p->job->points_key, .cost = p->cost};
    pool_item *item = &p->item;
    int rc = pool_submit_fair(r->workers, &opts, &item, 1);
    if (rc != 0) {
        ms_mutex_lock(&r->lock);
        r->in_pool--;
        ms_mutex_unlock(&r->lock);
    }
    return rc;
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
        if (redis_job_fail(r, j, &e) != 0)
            return -ENOTCONN;
    } else if (!j->ended && redis_wall_s() > j->deadline) {
        api_error_set(&e, 504, "deadline_exceeded", NULL, "the sweep ran longer than its limit of %g s",
                      r->cfg.deadline_s);
        if (redis_job_fail(r, j, &e) != 0)
            return -ENOTCONN;
    }
    const budget *b = pool_budget(r->workers);
    const size_t cost = b && !j->ended && k < j->sw.points ? sweep_point_cost_bytes(&j->sw, k) : 0;
    if (b && !budget_could_fit(b, cost)) { /* never runs here: fail the job rather than wait forever */
        api_error_set(&e, 503, "over_budget", NULL,
                      "point %zu of the sweep needs %zu MB, more than the server's memory budget of %zu MB; "
                      "ask for fewer samples", k, cost >> 20, budget_limit(b) >> 20);
        if (redis_job_fail(r, j, &e) != 0)
            return -ENOTCONN;
    }
    if (j->ended || k >= j->sw.points) {
        atomic_fetch_add(&r->skipped, 1);
        return redis_entry_ack(r, j, entry);
    }
    rpoint *p = calloc(1, sizeof *p);
    if (!p)
        return -ENOMEM; /* stays pending: claimed again later */
    p->item.work = point_work;
    p->r = r;
    p->job = j;
    p->k = k;
    p->cost = cost;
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
            rc = redis_entry_ack(r, j, e->element[0]->str); /* not ours: never parseable */
        else
            rc = take_entry(r, j, e->element[0]->str, (size_t)k,
                            claimed ? delivery_count(r, j, e->element[0]->str) : 1);
        if (rc == -ENOTCONN)
            return rc;
    }
    return (int)entries->elements;
}

size_t redis_window_room(const redis_jobs *r)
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

int redis_claim_idle(redis_jobs *r)
{
    for (size_t i = 0; i < r->norder && redis_window_room(r) > 0; i++)
        if (!r->order[i]->ended && claim_job(r, r->order[i], redis_window_room(r)) != 0)
            return -ENOTCONN;
    return 0;
}

/* What XREADGROUP on j's stream gave (directly or from CELLS_LUA): its
 * entries taken; none left marks j drained until the next refresh.
 * Returns how many, or -ENOTCONN. */
int redis_take_read_reply(redis_jobs *r, rjob *j, const redisReply *xread)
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
    const int taken = redis_take_read_reply(r, j, rep);
    freeReplyObject(rep);
    return taken < 0 ? taken : 0;
}

/* The queued jobs take turns: the next one after the job read from last
 * that still has unread points, and its share of `room` (at most the
 * room); it becomes the one read from last.  NULL if none. */
rjob *redis_next_to_read(redis_jobs *r, size_t room, size_t *share)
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
int redis_read_new(redis_jobs *r)
{
    const size_t held = r->held;
    for (size_t tries = 0; tries < r->norder && redis_window_room(r) > 0; tries++) {
        size_t share = 0;
        rjob *j = redis_next_to_read(r, redis_window_room(r), &share);
        if (!j)
            break;
        if (read_job(r, j, share) != 0)
            return -ENOTCONN;
    }
    return (int)(r->held - held);
}

/* Points the pool refused (its queue was full), offered again. */
void redis_resubmit_waiting(redis_jobs *r)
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

/* With nothing held: waits up to IDLE_MS in Redis for a job submitted
 * anywhere (its points all queued), so every idle replica starts on it at
 * once.  -ENOTCONN. */
int redis_await_submitted(redis_jobs *r)
{
    redisReply *rep = redis_conn_cmd(&r->disp, "XREAD COUNT 100 BLOCK %d STREAMS " RK_SUBMITTED " %s", IDLE_MS,
                                     r->submitted_seen);
    if (!rep)
        return -ENOTCONN;
    if (redis_reply_is(rep, REDIS_REPLY_ERROR)) { /* e.g. LOADING: it answers at once, so wait here */
        freeReplyObject(rep);
        redis_dispatch_pause(r, IDLE_MS / 1000.0);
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
