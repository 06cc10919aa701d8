/*
 * live_session.h - X-Live-Session: a client that re-runs as a student
 * drags a slider keeps only its latest request.  A session is keyed by
 * (client, value), the client as the fair queue keys it (client_addr.h),
 * so one client can never touch another's requests.
 *
 * Per session: `current`, the latest request (the only one not
 * superseded), and `holder`, the one request given to the pool and not
 * finished (waiting in the fair queue, starting or running).  When a
 * request arrives for a session that has a current one, that one is
 * superseded: if it is parked (below) or still waits in the fair queue,
 * it is handed back to the caller to answer 409 at once (phase "queued");
 * a waiting one gives the newcomer its place in the queue
 * (pool_replace_waiting), so a session re-sending faster than its turn
 * comes round is still served at its turn, with its latest request (had
 * it gone to the back each time, it would never be served).  If it has
 * left the queue it keeps the pool until its models return, which they do
 * at their next solver check, its cancel flag being set (phase
 * "running"), and the newcomer is parked: suspended, but not given to the
 * pool.  When the holder finishes (live_finished), the parked request is
 * submitted in its place.  So at most one request
 * per session is ever in the pool, and `mecanum_live_running_max`, which
 * counts requests between their first model's start and their finish,
 * measures that.
 *
 * Memory: a session lives only while it has a current or holding request,
 * and is freed with the last; an idle session holds nothing (so there is
 * no idle one to evict).  At most `per_client` sessions per client and
 * `total` in all; a request that would open one more is refused
 * (-EUSERS: the caller answers 503 busy).  Each holds one request's
 * connection at least, so the connection limits bound them too.
 *
 * Threads and lock: arrivals on MHD's thread; live_started and
 * live_finished on the workers.  One mutex (rank LOCK_LIVE, below the
 * pool's: it is held around pool_withdraw and pool_submit_fair, so that a
 * request's move between parked, queued and running is one step seen by
 * both threads) guards every session and link; the counters are atomics.
 * Nothing else is called under it.
 *
 * Ownership: the table owns its sessions.  A live_link lives in the
 * request's own state; the caller keeps it (and its items) alive until
 * live_finished returned for it, or it was handed back superseded or
 * refused.
 */
#ifndef MECANUM_LIVE_SESSION_H
#define MECANUM_LIVE_SESSION_H

#include <stdatomic.h>
#include <stddef.h>

#include "api/outbuf.h"
#include "api/request.h"
#include "sched/fair_queue.h"
#include "sched/pool.h"

/* Longest X-Live-Session value (contract: 1..64 of [A-Za-z0-9_-]). */
#define LIVE_NAME_MAX 64

typedef struct live_sessions live_sessions;
struct live_session;

/* One request's place in its session; set up by live_arrive. */
typedef struct live_link {
    struct live_session *session; /* NULL: detached (answered, or not live) */
    atomic_int superseded;        /* 1: answer 409 superseded, whatever the models did */
    atomic_int *cancel;           /* the request's cancel flag, set with superseded */
    pool *pool;
    pool_batch_opts opts;         /* to submit it later (opts.id points to id) */
    char client[FQ_KEY_MAX + 1], id[FQ_ID_MAX + 1];
    pool_item *items[API_MAX_MODELS];
    size_t n;
    int counted;                  /* its start counted in the session's running */
    void *owner;                  /* the caller's, handed back with the link */
} live_link;

/* per_client, total >= 1.  NULL when out of memory. */
live_sessions *live_sessions_create(size_t per_client, size_t total);
/* Every session must be gone (no request left). */
void live_sessions_destroy(live_sessions *t);

/* The X-Live-Session value v checked: 1 if of the contract's form, else 0. */
int live_name_valid(const char *v);

/*
 * On MHD's thread: the request of `link` (its pool, opts, client, items,
 * n, cancel and owner filled; opts.client is taken from link->client)
 * joins session `name`.  Returns 1 if it was given to the pool, 0 if
 * parked behind a running predecessor, or, with the link detached and
 * nothing queued: -EUSERS (too many sessions), or pool_submit_fair's
 * refusal.  *superseded is set to a predecessor that is detached and must
 * be answered 409 now (phase "queued"), else NULL.
 */
int live_arrive(live_sessions *t, const char *name, live_link *link, live_link **superseded);

/* On a worker, when the link's request's first model starts. */
void live_started(live_sessions *t, live_link *link);

/*
 * On the worker that finishes the link's request, before answering it:
 * detaches it and, if a parked request waits in its session, submits that
 * one.  Returns NULL, or that request with *rc its submission's refusal:
 * detached, to be answered by the caller (503) from this thread.
 */
live_link *live_finished(live_sessions *t, live_link *link, int *rc);

/* The mecanum_live_* lines of /metrics. */
void live_metrics_write(outbuf *b, live_sessions *t);

#endif
