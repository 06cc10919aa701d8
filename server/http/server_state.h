/*
 * server_state.h - the state shared by the HTTP front and the endpoints:
 * the server itself and one request_state per request.  Internal to server/;
 * the design (threads, lock order, ownership, shutdown steps) is in
 * server/README.md.
 */
#ifndef MECANUM_SERVER_STATE_H
#define MECANUM_SERVER_STATE_H

#include <microhttpd.h>
#include <pthread.h>
#include <stdatomic.h>
#include <stddef.h>
#include <string.h>

#include "base/lock_order.h"
#include "api/handler.h"
#include "cached_doc.h"
#include "client_addr.h"
#include "conn_guard.h"
#include "config.h"
#include "metrics.h"
#include "sched/pool.h"
#include "static_files.h"
#include "upload_share.h"
#include "jobs/job_store.h"
#include "jobs/sweep_jobs.h"

struct server {
    server_config cfg;
    struct MHD_Daemon *daemon;
    pool *workers;
    budget *budget; /* bytes requests hold (budget.h); the pool reserves, we release */
    upload_share *uploads; /* of them, what bodies may hold per address (upload_share.h) */
    sweep_jobs *sweeps; /* synchronous sweeps, and jobs when they are in memory */
    job_store jobs;     /* where asynchronous jobs live, picked at start (job_store.h) */
    struct conn_guard *guard; /* slow clients and per-address caps (conn_guard.h) */
    struct live_sessions *live; /* X-Live-Session (endpoints/live_session.h) */
    static_root root;
    int has_root;
    cached_doc openapi_doc, presets_doc; /* MHD's thread only (cached_doc.h) */
    int port;
    atomic_int shutting_down;
    atomic_int active; /* request states alive */
    /* Lock order: a leaf.  Guards `inflight` only; nothing else is locked
     * while it is held (server/README.md, "Lock order"). */
    ms_mutex inflight_lock;
    struct simulation *inflight; /* suspended simulations (endpoints/simulations.c) */
    /* Lock order: a leaf.  Only pairs `done_cond` with `active` for the
     * last step of the shutdown (server_stop waits, on_completed signals). */
    ms_mutex done_lock;
    pthread_cond_t done_cond;
};
typedef struct server server;

/* What a request is, set by the router (endpoints/routes.c) once its
 * headers are in; it says which endpoint owns `part`. */
typedef enum request_kind {
    REQ_PLAIN = 0,  /* answered from its first callbacks: GET, HEAD, errors */
    REQ_SIMULATE,   /* POST simulate: endpoints/simulations.c */
    REQ_COMPARE,    /* POST compare: endpoints/simulations.c */
    REQ_CHARACTERIZE, /* POST characterize: endpoints/simulations.c */
    REQ_SWEEP,      /* POST sweep: endpoints/sweep_endpoints.c */
    REQ_JOB_RESULT, /* GET a job's result rebuilt on a worker (job_store_result_is_work) */
} request_kind;

/*
 * One request: what every kind has (connection, client, clock, budget
 * reservation, body, reply, the suspend/resume seam) and, behind `part`,
 * what only its kind has.  The part's type is private to the endpoint
 * that owns it (simulations.c's models and results, sweep_endpoints.c's
 * sweep or job id), so a reader of one path never sees another's fields.
 * The endpoint allocates the part when it starts the work and sets
 * free_part; on_completed (main/http_server.c) calls it.
 */
typedef struct request_state {
    /* who and when */
    server *srv;
    struct MHD_Connection *conn;
    metrics_endpoint ep;
    request_kind kind;
    char method[16];
    char path[160];
    client_addr client; /* who, for fairness and per-client caps (client_addr.h) */
    double t0;
    double deadline;  /* clock_mono_s() by which it must be answered; 0: none */
    struct conn_track *track; /* the connection's (conn_guard.h), or NULL */

    /* memory: the budget (budget.h) */
    size_t cost;      /* bytes it will hold (api/request_cost.h) */
    size_t reserved;  /* of them, reserved from the budget and not yet released */

    /* the body (request_body.h) */
    int is_post;      /* simulate, compare or sweep: wants a body */
    char *body;
    size_t len, cap;
    size_t body_reserved; /* budget bytes held for the body buffer */
    size_t body_share;    /* of them, taken from the client's upload share */
    int over_budget;  /* the body did not fit the memory budget */
    int too_large;
    size_t discarded; /* bytes read and dropped after too_large */

    /* the work, once started on a worker (endpoints/submit.h) */
    int work_started; /* the call after the body (or headers) started it */
    atomic_int cancel; /* 1: stop the work (client gone, shutdown) */
    atomic_int done;   /* the reply in resp is ready */
    atomic_int gate;   /* see submit_and_suspend */
    void *part;        /* the kind's own state, owned by its endpoint; or NULL */
    void (*free_part)(void *part);

    /* the reply (replies.h, response_gzip.h) */
    int status;
    size_t bytes;
    int in_first_call;              /* inside the request's first callback */
    int must_close;                 /* framing unknown: answer now, then close */
    struct MHD_Response *deferred;  /* reply kept for a later callback (replies.h) */
    unsigned deferred_status;
    api_response resp;
    int varies_by_encoding;   /* resp may be gzip'd (response_gzip.h) */
    int gzip_ok;              /* the client accepts gzip */
    int gzipped;              /* resp.body is a gzip stream */
    const char *resp_header;  /* one extra header for resp, or NULL */
    char resp_header_value[64];
} request_state;

/* 1 for GET and HEAD, the methods that read. */
static inline int is_get_or_head(const char *method)
{
    return strcmp(method, MHD_HTTP_METHOD_GET) == 0 || strcmp(method, MHD_HTTP_METHOD_HEAD) == 0;
}

#endif
