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
#include <sys/random.h>
#include <time.h>

#include "../api/handler.h"
#include "clock.h"

/* How long the dispatcher waits before retrying a pool whose queue was full. */
#define RETRY_NS 5000000L

typedef enum cancel_reason { NOT_CANCELLED = 0, BY_USER, BY_DEADLINE, BY_SHUTDOWN, BY_ERROR } cancel_reason;

typedef struct sweep_job {
    char id[SWEEP_JOB_ID_LEN + 1];
    sweep sw;
    atomic_int cancel;     /* every point's solver watches it */
    sweep_job_status status;
    int finishing;         /* the dispatcher is encoding it (no lock held) */
    cancel_reason reason;
    api_error err;         /* BY_ERROR / BY_DEADLINE */
    size_t points, next, inflight, done;
    unsigned long long last_served;
    double created, finished, deadline, expires;
    char *result;          /* async, SWEEP_DONE: the encoded grid */
    size_t result_len;
    sweep_done_fn done_fn; /* NULL: an asynchronous job */
    void *ctx;
    struct sweep_job *next_job;
} sweep_job;

typedef struct point_item {
    pool_item item; /* first: the pool hands us this pointer */
    sweep_jobs *m;
    sweep_job *job;
    size_t k;
} point_item;

struct sweep_jobs {
    pool *workers;
    sweep_jobs_config cfg;
    pthread_mutex_t lock;
    pthread_cond_t wake;   /* a point finished, a job arrived or was cancelled, stop */
    pthread_t thread;
    int thread_started;
    sweep_job *jobs;       /* unfinished sweeps and kept async jobs */
    size_t active, kept, inflight;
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
    free(j->result);
    free(j);
}

/* Under the lock. */
static void cancel_job(sweep_jobs *m, sweep_job *j, cancel_reason why)
{
    if (!is_unfinished(j) || j->reason != NOT_CANCELLED)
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
    int rc = sweep_run_point(&j->sw, pi->k, &e);
    pthread_mutex_lock(&m->lock);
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
    pthread_mutex_unlock(&m->lock);
    free(pi);
}

/* ---- dispatcher ---- */

/* Under the lock: the unfinished sweep that should get the next point. */
static sweep_job *pick(sweep_jobs *m)
{
    sweep_job *best = NULL;
    for (sweep_job *j = m->jobs; j; j = j->next_job) {
        if (!is_unfinished(j) || j->finishing || j->reason != NOT_CANCELLED || j->next >= j->points)
            continue;
        if (!best || j->inflight < best->inflight ||
            (j->inflight == best->inflight && j->last_served < best->last_served))
            best = j;
    }
    return best;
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
        pthread_mutex_unlock(&m->lock);
        int rc = pool_submit(m->workers, &pi->item);
        pthread_mutex_lock(&m->lock);
        if (rc != 0) {
            /* only this thread hands out points, so the undo is exact */
            j->next--;
            j->inflight--;
            m->inflight--;
            if (j->next == 0 && j->done == 0)
                j->status = SWEEP_QUEUED;
            free(pi);
            if (rc == -EAGAIN)
                return 1;
            for (sweep_job *o = m->jobs; o; o = o->next_job) /* the pool is shutting down */
                cancel_job(m, o, BY_SHUTDOWN);
            return 0;
        }
    }
    return 0;
}

/* Without the lock; j is marked finishing, so nobody else touches it. */
static int encode_finished(sweep_job *j, char **body, size_t *len)
{
    api_error e;
    *body = NULL;
    *len = 0;
    switch (j->reason) {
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
    case BY_DEADLINE: e = j->err; break;
    case BY_SHUTDOWN:
        api_error_set(&e, 503, "shutting_down", NULL, "the server is shutting down; retry elsewhere");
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
            j->finishing = 1;
            pthread_mutex_unlock(&m->lock);
            char *body;
            size_t len;
            int status = encode_finished(j, &body, &len);
            pthread_mutex_lock(&m->lock);
            j->finishing = 0;
            j->finished = clock_mono_s();
            j->status = j->reason == NOT_CANCELLED ? SWEEP_DONE
                        : j->reason == BY_ERROR || j->reason == BY_DEADLINE ? SWEEP_FAILED
                                                                            : SWEEP_CANCELLED;
            m->active--;
            if (is_async(j)) {
                j->result = body;
                j->result_len = len;
                j->expires = j->finished + m->cfg.ttl_s;
                sweep_free(&j->sw); /* the result is encoded: keep only that */
            } else {
                for (sweep_job **pp = &m->jobs; *pp; pp = &(*pp)->next_job)
                    if (*pp == j) {
                        *pp = j->next_job;
                        break;
                    }
                pthread_mutex_unlock(&m->lock);
                j->done_fn(j->ctx, status, body, len);
                job_free(j);
                pthread_mutex_lock(&m->lock);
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
            if (now >= j->deadline) {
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
    sweep_jobs *m = arg;
    pthread_mutex_lock(&m->lock);
    for (;;) {
        const unsigned long long seen = m->events;
        double next = enforce_times(m, clock_mono_s());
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
        pthread_cond_timedwait(&m->wake, &m->lock, &ts);
    }
    pthread_mutex_unlock(&m->lock);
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
    m->cfg = *cfg;
    pthread_mutex_init(&m->lock, NULL);
    pthread_condattr_t ca;
    pthread_condattr_init(&ca);
    pthread_condattr_setclock(&ca, CLOCK_MONOTONIC);
    pthread_cond_init(&m->wake, &ca);
    pthread_condattr_destroy(&ca);
    int rc = pthread_create(&m->thread, NULL, dispatcher_main, m);
    if (rc != 0) {
        pthread_cond_destroy(&m->wake);
        pthread_mutex_destroy(&m->lock);
        free(m);
        return -rc;
    }
    m->thread_started = 1;
    *out = m;
    return 0;
}

static int make_id(char *id)
{
    unsigned char r[SWEEP_JOB_ID_LEN / 2];
    if (getrandom(r, sizeof r, 0) != (ssize_t)sizeof r)
        return -EIO;
    for (size_t i = 0; i < sizeof r; i++)
        snprintf(id + 2 * i, 3, "%02x", r[i]);
    return 0;
}

int sweep_jobs_submit(sweep_jobs *m, sweep *s, sweep_done_fn done, void *ctx, char *id)
{
    sweep_job *j = calloc(1, sizeof *j);
    if (!j)
        return -ENOMEM;
    j->done_fn = done;
    j->ctx = ctx;
    if (is_async(j) && make_id(j->id) != 0) {
        free(j);
        return -EIO;
    }
    j->points = s->points;
    j->created = clock_mono_s();
    pthread_mutex_lock(&m->lock);
    int rc = 0;
    if (m->stopping)
        rc = -EPIPE;
    else if (m->active >= m->cfg.max_active || (is_async(j) && m->kept >= m->cfg.max_kept))
        rc = -EAGAIN;
    if (rc == 0) {
        j->sw = *s;
        memset(s, 0, sizeof *s);
        j->sw.cancel = &j->cancel;
        j->deadline = j->created + (is_async(j) ? m->cfg.async_deadline_s : m->cfg.sync_deadline_s);
        j->next_job = m->jobs;
        m->jobs = j;
        m->active++;
        if (is_async(j)) {
            m->kept++;
            memcpy(id, j->id, sizeof j->id);
        }
        m->events++;
        pthread_cond_signal(&m->wake);
    }
    pthread_mutex_unlock(&m->lock);
    if (rc != 0)
        free(j);
    return rc;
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
    pthread_mutex_lock(&m->lock);
    sweep_job *j = find(m, id);
    if (j)
        fill_info(j, info);
    pthread_mutex_unlock(&m->lock);
    return j ? 0 : -ENOENT;
}

int sweep_jobs_result(sweep_jobs *m, const char *id, sweep_job_info *info, char **body, size_t *len)
{
    *body = NULL;
    *len = 0;
    int rc = -ENOENT;
    pthread_mutex_lock(&m->lock);
    sweep_job *j = find(m, id);
    if (j) {
        fill_info(j, info);
        rc = -EBUSY;
        if (j->status == SWEEP_DONE && j->result) {
            rc = -ENOMEM;
            *body = malloc(j->result_len);
            if (*body) {
                memcpy(*body, j->result, j->result_len);
                *len = j->result_len;
                rc = 0;
            }
        }
    }
    pthread_mutex_unlock(&m->lock);
    return rc;
}

int sweep_jobs_cancel(sweep_jobs *m, const char *id, sweep_job_info *info)
{
    int rc = -ENOENT;
    pthread_mutex_lock(&m->lock);
    sweep_job *j = find(m, id);
    if (j && is_unfinished(j)) {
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
    pthread_mutex_unlock(&m->lock);
    return rc;
}

void sweep_jobs_counts(sweep_jobs *m, size_t *active, size_t *kept)
{
    pthread_mutex_lock(&m->lock);
    *active = m->active;
    *kept = m->kept;
    pthread_mutex_unlock(&m->lock);
}

void sweep_jobs_stop(sweep_jobs *m)
{
    pthread_mutex_lock(&m->lock);
    m->stopping = 1;
    for (sweep_job *j = m->jobs; j; j = j->next_job)
        cancel_job(m, j, BY_SHUTDOWN);
    m->events++;
    pthread_cond_signal(&m->wake);
    const int join = m->thread_started;
    m->thread_started = 0;
    pthread_mutex_unlock(&m->lock);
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
    pthread_mutex_destroy(&m->lock);
    free(m);
}
