/* redis_dispatch.c - the dispatcher thread of Redis jobs: its loop, which
 * writes back, watches, reads and waits in turn (redis_writer.c,
 * redis_watcher.c, redis_reader.c), and its stop.  See redis_jobs.h for
 * the design, threads and lock rule. */
#include "redis_dispatch_internal.h"

#include "base/clock.h"
#include "base/thread_name.h"

/* Sleeps `s`, waking early only to stop: not on points coming back (they
 * wait in `done` while Redis cannot take them, and waking on them would
 * spin). */
void redis_dispatch_pause(redis_jobs *r, double s)
{
    struct timespec until;
    clock_deadline_after_ms(&until, (long)(s * 1000));
    ms_mutex_lock(&r->lock);
    while (!atomic_load(&r->stopping) && ms_cond_timedwait(&r->wake, &r->lock, &until) == 0) {
    }
    ms_mutex_unlock(&r->lock);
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

/* On stop: points still running are stopped; those the pool refused are
 * kept (in `taken`) to be handed back. */
static void stop_points(redis_jobs *r)
{
    for (rjob *j = r->cache; j; j = j->next)
        atomic_store(&j->cancel, 1);
    r->waiting = NULL;
}

static int pool_has_points(redis_jobs *r)
{
    ms_mutex_lock(&r->lock);
    const int any = r->in_pool > 0;
    ms_mutex_unlock(&r->lock);
    return any;
}

/* After the loop: the points still running are stopped and waited for,
 * what finished is written if Redis takes it, and the rest is handed back
 * to the other replicas at once (if Redis is gone, it stays pending and is
 * claimed after claim_after_s). */
static void finish(redis_jobs *r)
{
    stop_points(r);
    while (pool_has_points(r))
        wait_done(r, 50);
    if (redis_conn_ensure(&r->disp) && redis_write_back(r) == 0)
        redis_hand_back(r);
    redis_release_unwritten(r);
    redis_cache_clear(r);
}

void *redis_dispatch_main(void *arg)
{
    thread_name_set("mecanum-redis");
    redis_jobs *r = arg;
    while (!atomic_load(&r->stopping)) {
        if (!redis_conn_ensure(&r->disp)) {
            redis_dispatch_pause(r, 0.2); /* finished points wait in `done` */
            continue;
        }
        if (redis_write_back(r) != 0) {
            redis_dispatch_pause(r, RETRY_S);
            continue;
        }
        redis_watch(r);
        redis_resubmit_waiting(r);
        if (redis_read_new(r) != 0)
            continue;
        if (r->held == 0)
            redis_await_submitted(r);
        else if (wait_done(r, r->written ? (long)(WRITE_WAIT_S * 1000) : 50))
            r->next_poll = 0; /* a job submitted here: into the order now */
    }
    finish(r);
    return NULL;
}
