/* sweep_jobs.c - see sweep_jobs.h for threads, fair sharing, the lock rule
 * and ownership. */
#include "sweep_jobs.h"

#include <errno.h>
#include <math.h>
#include <pthread.h>
#include <stdatomic.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "base/lock_order.h"
#include "api/handler.h"
#include "base/clock.h"
#include "base/thread_name.h"
#include "base/compress.h"
#include "job_id.h"
#include "model/bulk.h"

/* How long the dispatcher waits before retrying a pool whose queue was full. */
#define RETRY_NS 5000000L

/* BY_REFUSAL: a synchronous sweep that could not finish by its deadline,
 * stopped before its first point (503 with an estimated Retry-After). */
typedef enum cancel_reason {
    NOT_CANCELLED = 0, BY_USER, BY_DEADLINE, BY_SHUTDOWN, BY_ERROR, BY_REFUSAL, BY_HANGUP
} cancel_reason;

/* Weight of the newest point in the running mean of a sweep's point seconds. */
#define POINT_EWMA 0.2

typedef struct sweep_job {
    char id[SWEEP_JOB_ID_LEN + 1];
    char client[FQ_KEY_MAX + 1]; /* who sent it: per-client caps, and who may delete it */
    char token[SWEEP_JOB_ID_LEN + 1]; /* asynchronous: lets another client delete it */
    char points_key[FQ_KEY_MAX + 1]; /* its points' key in the pool's fair queue:
                                      * "<client> sweeps", a share of its own, so the
                                      * client's single requests do not queue behind
                                      * its points */
    sweep sw;
    atomic_int cancel;     /* every point's solver watches it */
    sweep_job_status status;
    int finishing;         /* the dispatcher is encoding it (no lock held) */
    cancel_reason reason;
    api_error err;         /* BY_ERROR / BY_DEADLINE */
    size_t points, next, inflight, done;
    unsigned long long last_served;
    double created, finished, deadline, expires;
    double point_s;        /* running mean of this sweep's point wall seconds; 0: none
                            * timed yet.  Its own: points of two sweeps may differ
                            * a thousandfold (t_end, torques, samples, models). */
    unsigned long long base_key; /* sweep_base_key: untimed, it is priced as a timed
                                  * sweep of the same base is (0: never) */
    unsigned retry_after_s; /* BY_REFUSAL: the estimate given back */
    char *result;          /* async, SWEEP_DONE: the encoded grid */
    size_t result_len;
    char *result_gz;       /* and its gzip stream, or NULL (too small, no gain) */
    size_t result_gz_len;
    sweep_done_fn done_fn; /* NULL: an asynchronous job */
    void *ctx;
    const atomic_int *abandon; /* synchronous: the client hung up (read until done_fn) */
    struct sweep_job *next_job;
} sweep_job;

typedef struct point_item {
    pool_item item; /* first: the pool hands us this pointer */
    sweep_jobs *m;
    sweep_job *job;
    size_t k;
} point_item;

/* Why a point that can never fit the budget fails its sweep. */
static void over_budget_error(api_error *e, size_t k, size_t cost, const budget *b)
{
    api_error_set(e, 503, "over_budget", NULL,
                  "point %zu of the sweep needs %zu MB, more than the server's memory budget of %zu MB; "
                  "ask for fewer samples", k, cost >> 20, budget_limit(b) >> 20);
}

struct sweep_jobs {
    pool *workers;
    budget *budget;        /* the pool's (NULL: none): points reserve their cost from it */
    sweep_jobs_config cfg;
    ms_mutex lock;
    pthread_cond_t wake;   /* a point finished, a job arrived or was cancelled, stop */
    pthread_t thread;
    int thread_started;
    sweep_job *jobs;       /* unfinished sweeps and kept async jobs */
    size_t active, kept, inflight;
    size_t nworkers;       /* the pool's, read once at creation */
    unsigned long long serial; /* dispatch counter, for ties in fair sharing */
    unsigned long long events; /* bumped with every wake signal: none is lost
                                * while the dispatcher has the lock released */
    int stopping;
};

static int is_async(const sweep_job *j)
{
    return j->done_fn == NULL;
}

static int is_unfinished(const sweep_job *j)
{
    return j->status == SWEEP_QUEUED || j->status == SWEEP_RUNNING;
}

static void job_free(sweep_job *j)
{
    if (!j)
        return;
    sweep_free(&j->sw);
    bulk_free(j->result);
    bulk_free(j->result_gz);
    free(j);
}

/* Under the lock.  A finishing job is past cancelling: its outcome is
 * being encoded from the reason it had when it started finishing. */
static void cancel_job(sweep_jobs *m, sweep_job *j, cancel_reason why)
{
    if (!is_unfinished(j) || j->finishing || j->reason != NOT_CANCELLED)
        return;
    j->reason = why;
    atomic_store(&j->cancel, 1);
    m->events++;
    pthread_cond_signal(&m->wake);
}

/* ---- workers ---- */

static void point_work(pool_item *item)
{
    point_item *pi = (point_item *)item;
    sweep_jobs *m = pi->m;
    sweep_job *j = pi->job;
    api_error e;
    const double t0 = clock_mono_s();
    int rc = sweep_run_point(&j->sw, pi->k, &e);
    const double took = clock_mono_s() - t0;
    if (item->reserved) /* its results are gone: only the grid cells stay */
        budget_release(m->budget, item->reserved);
    ms_mutex_lock(&m->lock);
    if (rc == 0)
        j->point_s = j->point_s > 0 ? (1 - POINT_EWMA) * j->point_s + POINT_EWMA * took : took;
    j->inflight--;
    m->inflight--;
    j->done++;
    if (rc != 0 && j->reason == NOT_CANCELLED) {
        /* the first failure stops the rest of the sweep */
        j->err = e;
        j->reason = BY_ERROR;
        atomic_store(&j->cancel, 1);
    }
    m->events++;
    pthread_cond_signal(&m->wake);
    ms_mutex_unlock(&m->lock);
    free(pi);
}

/* ---- dispatcher ---- */

static int wants_points(const sweep_job *j)
{
    return is_unfinished(j) && !j->finishing && j->reason == NOT_CANCELLED && j->next < j->points;
}

/* 1 if a should get the next point before b: synchronous sweeps first,
 * earliest deadline first among them (so they finish one after another
 * instead of all failing together at their deadline); jobs share equally
 * (fewest points in flight, then the one served longest ago). */
static int goes_before(const sweep_job *a, const sweep_job *b)
{
    if (is_async(a) != is_async(b))
        return !is_async(a);
    if (!is_async(a) && a->deadline != b->deadline)
        return a->deadline < b->deadline;
    if (a->inflight != b->inflight)
        return a->inflight < b->inflight;
    return a->last_served < b->last_served;
}

/* Under the lock: the unfinished sweep that should get the next point. */
static sweep_job *pick(sweep_jobs *m)
{
    sweep_job *best = NULL;
    for (sweep_job *j = m->jobs; j; j = j->next_job)
        if (wants_points(j) && (!best || goes_before(j, best)))
            best = j;
    return best;
}

/* Under the lock: j's measured point time, or else that of a timed sweep
 * of the same base (a class running one scenario); 0 if none. */
static double point_time(const sweep_jobs *m, const sweep_job *j)
{
    if (j->point_s > 0 || j->base_key == 0)
        return j->point_s;
    for (const sweep_job *o = m->jobs; o; o = o->next_job)
        if (o->base_key == j->base_key && o->point_s > 0)
            return o->point_s;
    return 0;
}

/* Under the lock: seconds until j would be done, serving first every
 * sweep that goes before it, each at its own point time (point_time) over
 * the pool's workers.  A sweep with none counts 0: the estimate is a
 * lower bound, never the cost of an unlike sweep lent to it. */
static double expected_finish_s(const sweep_jobs *m, const sweep_job *j)
{
    double s = 0;
    for (const sweep_job *o = m->jobs; o; o = o->next_job)
        if (o == j || (wants_points(o) && goes_before(o, j)))
            s += (double)(o->points - o->done) * point_time(m, o);
    return s / (double)m->nworkers;
}

/* Under the lock: a synchronous sweep that cannot finish by its deadline
 * is refused now rather than failing with 504 after holding its share for
 * the whole deadline: one not started as soon as the estimate says so, one
 * already running (it started before any point was timed) only when the
 * estimate overshoots by a quarter, so noise does not waste its work. */
static void refuse_hopeless(sweep_jobs *m, double now)
{
    for (sweep_job *j = m->jobs; j; j = j->next_job) {
        if (is_async(j) || !wants_points(j))
            continue;
        const double need = expected_finish_s(m, j);
        const double margin = j->next == 0 ? 1.0 : 1.25;
        if (need > 0 && now + need > j->deadline && need > margin * (j->deadline - now)) {
            const double late = now + need - j->deadline;
            j->retry_after_s = late < 1 ? 1 : late > 120 ? 120 : (unsigned)ceil(late);
            api_error_set(&j->err, 503, "busy", NULL,
                          "the sweeps ahead of this one and its %zu points need at least %.0f s, more "
                          "than its deadline of %g s; retry later, or send it with "
                          "Prefer: respond-async to run it as a job",
                          j->points, need, m->cfg.sync_deadline_s);
            cancel_job(m, j, BY_REFUSAL);
        }
    }
}

/* Under the lock, returns with it held: submits points while the window
 * has room.  Returns 1 if the pool refused for lack of room (retry soon). */
static int dispatch(sweep_jobs *m)
{
    while (m->inflight < m->cfg.window) {
        sweep_job *j = pick(m);
        if (!j)
            return 0;
        point_item *pi = malloc(sizeof *pi);
        if (!pi)
            return 1;
        pi->item.work = point_work;
        pi->m = m;
        pi->job = j;
        pi->k = j->next++;
        j->inflight++;
        m->inflight++;
        j->last_served = ++m->serial;
        j->status = SWEEP_RUNNING;
        ms_mutex_unlock(&m->lock);
        /* the window bounds how many points wait; the budget, what the running ones hold */
        const size_t cost = m->budget ? sweep_point_cost_bytes(&j->sw, pi->k) : 0;
        const pool_batch_opts opts = {.client = j->points_key, .cost = cost};
        pool_item *item = &pi->item;
        int rc = pool_submit_fair(m->workers, &opts, &item, 1);
        ms_mutex_lock(&m->lock);
        if (rc != 0) {
            /* only this thread hands out points, so the undo is exact */
            j->next--;
            j->inflight--;
            m->inflight--;
            if (j->next == 0 && j->done == 0)
                j->status = SWEEP_QUEUED;
            if (rc == -E2BIG && j->reason == NOT_CANCELLED) { /* this point never fits: the sweep fails */
                over_budget_error(&j->err, pi->k, cost, m->budget);
                cancel_job(m, j, BY_ERROR);
            }
            free(pi);
            if (rc == -E2BIG)
                continue;
            if (rc == -EAGAIN || rc == -EDQUOT || rc == -ENOMEM)
                return 1;
            for (sweep_job *o = m->jobs; o; o = o->next_job) /* the pool is shutting down */
                cancel_job(m, o, BY_SHUTDOWN);
            return 0;
        }
    }
    return 0;
}

/* Without the lock; j is marked finishing, so nobody else writes its grid,
 * and `why`/`err` are the reason and error read under the lock before. */
static int encode_finished(sweep_job *j, cancel_reason why, const api_error *err, char **body,
                           size_t *len)
{
    api_error e;
    *body = NULL;
    *len = 0;
    switch (why) {
    case NOT_CANCELLED: {
        outbuf b;
        outbuf_init(&b, 0);
        if (sweep_write_json(&b, &j->sw) == 0) {
            *body = outbuf_steal(&b, len);
            return 200;
        }
        outbuf_free(&b);
        api_error_set(&e, 500, "internal", NULL, "out of memory while encoding the sweep");
        break;
    }
    case BY_ERROR:
    case BY_REFUSAL:
    case BY_DEADLINE: e = *err; break;
    case BY_SHUTDOWN:
        api_error_set(&e, 503, "shutting_down", NULL, "the server is shutting down; retry elsewhere");
        break;
    case BY_HANGUP:
        api_error_set(&e, 499, "client_closed", NULL, "the client closed the connection; the sweep was stopped");
        break;
    case BY_USER:
    default: api_error_set(&e, 409, "cancelled", NULL, "the sweep was cancelled"); break;
    }
    if (is_async(j))
        return e.status; /* its status (and j->err) say it all; only a grid is kept */
    api_response r = {0};
    if (api_encode_error(&e, &r) == 0) {
        *body = r.body;
        *len = r.len;
    }
    return e.status;
}

/* A gzip copy of a kept result when it saves bytes, trimmed to its length
 * (gzip_compress's buffer is a little larger than the input); *gz NULL
 * otherwise.  Like the kept result itself it is not held in the budget. */
static void gzip_if_worth(const char *body, size_t len, char **gz, size_t *gz_len)
{
    *gz = NULL;
    if (!body || len < GZIP_MIN_BYTES || gzip_compress(body, len, GZIP_API_LEVEL, gz, gz_len) != 0)
        return;
    if (*gz_len >= len) {
        bulk_free(*gz);
        *gz = NULL;
        return;
    }
    char *trimmed = bulk_realloc(*gz, *gz_len, *gz_len);
    if (trimmed)
        *gz = trimmed;
}

/* Under the lock, returns with it held: finishes every sweep whose points
 * have all come back (or that was cancelled and has none left in flight). */
static void finish_ready(sweep_jobs *m)
{
    int again = 1;
    while (again) {
        again = 0;
        for (sweep_job *j = m->jobs; j; j = j->next_job) {
            if (!is_unfinished(j) || j->finishing || j->inflight > 0 ||
                (j->reason == NOT_CANCELLED && j->next < j->points))
                continue;
            j->finishing = 1; /* from here cancel_job leaves reason and err alone */
            const cancel_reason why = j->reason;
            const api_error err = j->err;
            ms_mutex_unlock(&m->lock);
            char *body;
            size_t len;
            int status = encode_finished(j, why, &err, &body, &len);
            char *gz = NULL;
            size_t gz_len = 0;
            if (is_async(j) && why == NOT_CANCELLED && m->cfg.keep_gzip)
                gzip_if_worth(body, len, &gz, &gz_len); /* once, here: not on MHD's thread per GET */
            ms_mutex_lock(&m->lock);
            j->finishing = 0;
            j->finished = clock_mono_s();
            j->status = why == NOT_CANCELLED ? SWEEP_DONE
                        : why == BY_ERROR || why == BY_DEADLINE || why == BY_REFUSAL ? SWEEP_FAILED
                                                                                     : SWEEP_CANCELLED;
            m->active--;
            if (is_async(j)) {
                j->result = body;
                j->result_len = len;
                j->result_gz = gz;
                j->result_gz_len = gz_len;
                j->expires = j->finished + m->cfg.ttl_s;
                sweep_free(&j->sw); /* the result is encoded: keep only that */
            } else {
                for (sweep_job **pp = &m->jobs; *pp; pp = &(*pp)->next_job)
                    if (*pp == j) {
                        *pp = j->next_job;
                        break;
                    }
                const unsigned retry = status == 503 ? (why == BY_REFUSAL ? j->retry_after_s : 5) : 0;
                ms_mutex_unlock(&m->lock);
                j->done_fn(j->ctx, status, body, len, retry);
                job_free(j);
                ms_mutex_lock(&m->lock);
            }
            again = 1; /* the list may have changed while unlocked */
            break;
        }
    }
}

/* Under the lock: deadlines and expiry; returns the next time to look. */
static double enforce_times(sweep_jobs *m, double now)
{
    double next = now + 1.0;
    for (sweep_job **pp = &m->jobs; *pp;) {
        sweep_job *j = *pp;
        if (is_unfinished(j) && j->reason == NOT_CANCELLED) {
            if (j->abandon && atomic_load(j->abandon)) {
                cancel_job(m, j, BY_HANGUP);
            } else if (now >= j->deadline) {
                api_error_set(&j->err, 504, "deadline_exceeded", NULL,
                              "the sweep ran longer than its limit of %g s",
                              is_async(j) ? m->cfg.async_deadline_s : m->cfg.sync_deadline_s);
                cancel_job(m, j, BY_DEADLINE);
            } else {
                next = fmin(next, j->deadline);
            }
        } else if (!is_unfinished(j)) {
            if (now >= j->expires) {
                *pp = j->next_job;
                m->kept--;
                job_free(j);
                continue;
            }
            next = fmin(next, j->expires);
        }
        pp = &j->next_job;
    }
    return next;
}

static void *dispatcher_main(void *arg)
{
    thread_name_set("mecanum-sweeps");
    sweep_jobs *m = arg;
    ms_mutex_lock(&m->lock);
    for (;;) {
        const unsigned long long seen = m->events;
        double next = enforce_times(m, clock_mono_s());
        refuse_hopeless(m, clock_mono_s());
        int blocked = dispatch(m);
        finish_ready(m);
        if (m->stopping && m->active == 0)
            break;
        if (m->events != seen)
            continue; /* something happened while the lock was released */
        struct timespec ts;
        clock_gettime(CLOCK_MONOTONIC, &ts);
        long long ns = blocked ? RETRY_NS : (long long)(fmax(0.001, next - clock_mono_s()) * 1e9);
        ns += ts.tv_nsec;
        ts.tv_sec += (time_t)(ns / 1000000000LL);
        ts.tv_nsec = (long)(ns % 1000000000LL);
        ms_cond_timedwait(&m->wake, &m->lock, &ts);
    }
    ms_mutex_unlock(&m->lock);
    return NULL;
}

/* ---- public ---- */

int sweep_jobs_create(pool *workers, const sweep_jobs_config *cfg, sweep_jobs **out)
{
    *out = NULL;
    if (!workers || cfg->window == 0 || cfg->max_active == 0)
        return -EINVAL;
    sweep_jobs *m = calloc(1, sizeof *m);
    if (!m)
        return -ENOMEM;
    m->workers = workers;
    m->budget = pool_budget(workers); /* attached before: start_workers */
    m->cfg = *cfg;
    pool_stats st;
    pool_get_stats(workers, &st);
    m->nworkers = st.workers ? st.workers : 1;
    int rc = ms_mutex_init(&m->lock, LOCK_LEAF, "sweep jobs");
    if (rc == 0) {
        rc = clock_cond_init(&m->wake);
        if (rc == 0) {
            rc = pthread_create(&m->thread, NULL, dispatcher_main, m);
            if (rc != 0)
                pthread_cond_destroy(&m->wake);
        }
        if (rc != 0)
            ms_mutex_destroy(&m->lock);
    }
    if (rc != 0) {
        free(m);
        return -rc;
    }
    m->thread_started = 1;
    *out = m;
    return 0;
}

/* Under the lock: sweeps the client has queued or running. */
static size_t client_active(const sweep_jobs *m, const char *client)
{
    size_t n = 0;
    for (const sweep_job *j = m->jobs; j; j = j->next_job)
        n += is_unfinished(j) && strcmp(j->client, client) == 0;
    return n;
}

/* Under the lock: makes room for one more kept job by forgetting the
 * finished job that ended longest ago, preferring the client's own.
 * Returns 0, or -EAGAIN when every kept job is unfinished. */
static int evict_finished(sweep_jobs *m, const char *client)
{
    sweep_job **victim = NULL;
    int victim_own = 0;
    for (sweep_job **pp = &m->jobs; *pp; pp = &(*pp)->next_job) {
        const sweep_job *j = *pp;
        if (!is_async(j) || is_unfinished(j))
            continue;
        const int own = strcmp(j->client, client) == 0;
        if (!victim || own > victim_own || (own == victim_own && j->finished < (*victim)->finished)) {
            victim = pp;
            victim_own = own;
        }
    }
    if (!victim)
        return -EAGAIN;
    sweep_job *j = *victim;
    *victim = j->next_job;
    m->kept--;
    job_free(j);
    return 0;
}

/* Under the lock: why a new sweep from `client` cannot be taken, or 0. */
static int submit_refusal(sweep_jobs *m, int async, const char *client)
{
    if (m->stopping)
        return -EPIPE;
    if (m->cfg.max_per_client && client_active(m, client) >= m->cfg.max_per_client)
        return -EDQUOT;
    if (m->active >= m->cfg.max_active)
        return -EAGAIN;
    if (async && m->kept >= m->cfg.max_kept)
        return evict_finished(m, client);
    return 0;
}

/* sweep_jobs_submit, and the token of an asynchronous job into token
 * (NULL: not wanted). */
static int submit_with_token(sweep_jobs *m, sweep *s, const char *client, double arrived, sweep_done_fn done,
                             void *ctx, const atomic_int *abandon, char *id, char *token)
{
    sweep_job *j = calloc(1, sizeof *j);
    if (!j)
        return -ENOMEM;
    snprintf(j->client, sizeof j->client, "%s", client ? client : "");
    snprintf(j->points_key, sizeof j->points_key, "%.*s sweeps", FQ_KEY_MAX - 7, j->client);
    j->done_fn = done;
    j->ctx = ctx;
    j->abandon = done ? abandon : NULL;
    if (is_async(j) && (job_id_new(j->id) != 0 || job_id_new(j->token) != 0)) {
        free(j);
        return -EIO;
    }
    j->points = s->points;
    j->base_key = sweep_base_key(s); /* outside the lock: a print of the base */
    j->created = arrived > 0 ? arrived : clock_mono_s(); /* the deadline counts from here */
    ms_mutex_lock(&m->lock);
    int rc = submit_refusal(m, is_async(j), j->client);
    if (rc == 0) {
        j->sw = *s;
        memset(s, 0, sizeof *s);
        j->sw.cancel = &j->cancel;
        j->sw.yield = pool_yield; /* a sweep's points cannot hold every worker (pool.h) */
        j->sw.yield_ctx = m->workers;
        j->deadline = j->created + (is_async(j) ? m->cfg.async_deadline_s : m->cfg.sync_deadline_s);
        j->next_job = m->jobs;
        m->jobs = j;
        m->active++;
        if (is_async(j)) {
            m->kept++;
            memcpy(id, j->id, sizeof j->id);
            if (token)
                memcpy(token, j->token, sizeof j->token);
        }
        m->events++;
        pthread_cond_signal(&m->wake);
    }
    ms_mutex_unlock(&m->lock);
    if (rc != 0)
        free(j);
    return rc;
}

int sweep_jobs_submit(sweep_jobs *m, sweep *s, const char *client, double arrived, sweep_done_fn done, void *ctx,
                      const atomic_int *abandon, char *id)
{
    return submit_with_token(m, s, client, arrived, done, ctx, abandon, id, NULL);
}

/* Under the lock. */
static sweep_job *find(sweep_jobs *m, const char *id)
{
    for (sweep_job *j = m->jobs; j; j = j->next_job)
        if (is_async(j) && strcmp(j->id, id) == 0)
            return j;
    return NULL;
}

/* Under the lock. */
static void fill_info(const sweep_job *j, sweep_job_info *info)
{
    memset(info, 0, sizeof *info);
    memcpy(info->id, j->id, sizeof j->id);
    info->status = j->status;
    if (is_unfinished(j) && j->reason == BY_USER)
        info->status = SWEEP_CANCELLED; /* its last points are stopping */
    info->points = j->points;
    info->points_done = j->done;
    info->progress = j->points ? (double)j->done / (double)j->points : 1.0;
    const double now = clock_mono_s();
    info->elapsed_s = (is_unfinished(j) ? now : j->finished) - j->created;
    info->expires_in_s = is_unfinished(j) ? -1 : fmax(0, j->expires - now);
    if (j->status == SWEEP_FAILED)
        info->error = j->err;
}

int sweep_jobs_info(sweep_jobs *m, const char *id, sweep_job_info *info)
{
    ms_mutex_lock(&m->lock);
    sweep_job *j = find(m, id);
    if (j)
        fill_info(j, info);
    ms_mutex_unlock(&m->lock);
    return j ? 0 : -ENOENT;
}

int sweep_jobs_result(sweep_jobs *m, const char *id, sweep_job_info *info, int gzip_ok, char **body,
                      size_t *len, int *gzipped)
{
    *gzipped = 0;
    *body = NULL;
    *len = 0;
    int rc = -ENOENT;
    ms_mutex_lock(&m->lock);
    sweep_job *j = find(m, id);
    if (j) {
        fill_info(j, info);
        rc = -EBUSY;
        if (j->status == SWEEP_DONE && j->result) {
            const int gz = gzip_ok && j->result_gz;
            const size_t n = gz ? j->result_gz_len : j->result_len;
            rc = -ENOMEM;
            *body = bulk_alloc(n);
            if (*body) {
                memcpy(*body, gz ? j->result_gz : j->result, n);
                *len = n;
                *gzipped = gz;
                rc = 0;
            }
        }
    }
    ms_mutex_unlock(&m->lock);
    return rc;
}

int sweep_jobs_cancel(sweep_jobs *m, const char *id, const char *client, const char *token, sweep_job_info *info)
{
    int rc = -ENOENT;
    ms_mutex_lock(&m->lock);
    sweep_job *j = find(m, id);
    if (j && strcmp(j->client, client ? client : "") != 0 && !job_token_equal(j->token, token)) {
        rc = -EPERM;
    } else if (j && is_unfinished(j)) {
        cancel_job(m, j, BY_USER);
        fill_info(j, info);
        rc = 0;
    } else if (j) {
        fill_info(j, info);
        for (sweep_job **pp = &m->jobs; *pp; pp = &(*pp)->next_job)
            if (*pp == j) {
                *pp = j->next_job;
                break;
            }
        m->kept--;
        job_free(j);
        rc = 1;
    }
    ms_mutex_unlock(&m->lock);
    return rc;
}

void sweep_jobs_counts(sweep_jobs *m, size_t *active, size_t *kept)
{
    ms_mutex_lock(&m->lock);
    *active = m->active;
    *kept = m->kept;
    ms_mutex_unlock(&m->lock);
}

void sweep_jobs_stop(sweep_jobs *m)
{
    ms_mutex_lock(&m->lock);
    m->stopping = 1;
    for (sweep_job *j = m->jobs; j; j = j->next_job)
        cancel_job(m, j, BY_SHUTDOWN);
    m->events++;
    pthread_cond_signal(&m->wake);
    const int join = m->thread_started;
    m->thread_started = 0;
    ms_mutex_unlock(&m->lock);
    if (join)
        pthread_join(m->thread, NULL);
}

void sweep_jobs_destroy(sweep_jobs *m)
{
    if (!m)
        return;
    sweep_jobs_stop(m);
    while (m->jobs) {
        sweep_job *j = m->jobs;
        m->jobs = j->next_job;
        job_free(j);
    }
    pthread_cond_destroy(&m->wake);
    ms_mutex_destroy(&m->lock);
    free(m);
}

/* The memory store of job_store.h: asynchronous jobs in this engine. */
static int store_submit(void *impl, sweep *s, const char *client, double arrived, char *id, char *token)
{
    return submit_with_token(impl, s, client, arrived, NULL, NULL, NULL, id, token);
}
static int store_info(void *impl, const char *id, sweep_job_info *info)
{
    return sweep_jobs_info(impl, id, info);
}
static int store_result(void *impl, const char *id, sweep_job_info *info, int gzip_ok, char **body,
                        size_t *len, int *gzipped)
{
    return sweep_jobs_result(impl, id, info, gzip_ok, body, len, gzipped);
}
static int store_cancel(void *impl, const char *id, const char *client, const char *token, sweep_job_info *info)
{
    return sweep_jobs_cancel(impl, id, client, token, info);
}
static void store_no_metrics(void *impl, outbuf *b)
{
    (void)impl, (void)b; /* the engine's gauges are the server's (sweep_jobs_counts) */
}
static void store_not_owned(void *impl)
{
    (void)impl; /* the server stops and destroys the engine itself */
}

static const job_store_ops memory_store_ops = {
    .name = "memory", .result_is_work = 0,
    .submit = store_submit, .info = store_info, .result = store_result, .cancel = store_cancel,
    .write_metrics = store_no_metrics, .stop = store_not_owned, .destroy = store_not_owned,
};

void sweep_jobs_store(sweep_jobs *m, job_store *out)
{
    out->ops = &memory_store_ops;
    out->impl = m;
}
