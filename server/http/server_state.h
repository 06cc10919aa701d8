/*
 * server_state.h - the state shared by the files of the HTTP server: the
 * server itself and one request_state per request.  Internal to server/;
 * the design (threads, lock rule and order, ownership, shutdown steps) is
 * written in http_server.h.
 */
#ifndef MECANUM_SERVER_STATE_H
#define MECANUM_SERVER_STATE_H

#include <microhttpd.h>
#include <pthread.h>
#include <stdatomic.h>
#include <stddef.h>

#include "api/handler.h"
#include "client_addr.h"
#include "conn_guard.h"
#include "config.h"
#include "metrics.h"
#include "sched/pool.h"
#include "static_files.h"
#include "jobs/sweep_jobs.h"

struct server {
    server_config cfg;
    struct MHD_Daemon *daemon;
    pool *workers;
    budget *budget; /* bytes requests hold (budget.h); the pool reserves, we release */
    sweep_jobs *sweeps;
    struct conn_guard *guard; /* slow clients and per-address caps (conn_guard.h) */
    static_root root;
    int has_root;
    int port;
    atomic_int shutting_down;
    atomic_int active; /* request states alive */
    /* Lock order: a leaf.  Guards `inflight` only; nothing else is locked
     * while it is held (see http_server.h, "Lock order"). */
    pthread_mutex_t inflight_lock;
    struct request_state *inflight; /* suspended simulations */
    /* Lock order: a leaf.  Only pairs `done_cond` with `active` for the
     * last step of the shutdown (server_stop waits, on_completed signals). */
    pthread_mutex_t done_lock;
    pthread_cond_t done_cond;
};
typedef struct server server;

/* One unit of pool work for a request: a model of a simulation, or the
 * decoding of a sweep. */
typedef struct job {
    pool_item item; /* first: the pool hands us this pointer */
    struct request_state *rs;
    int index;
} job;

typedef struct request_state {
    server *srv;
    struct MHD_Connection *conn;
    metrics_endpoint ep;
    char method[16];
    char path[160];
    client_addr client; /* who, for fairness and per-client caps (client_addr.h) */
    double t0;
    double deadline;  /* clock_mono_s() by which it must be answered; 0: none */
    size_t cost;      /* bytes it will hold (api/request_cost.h) */
    size_t reserved;  /* of them, reserved from the budget and not yet released */
    atomic_int started; /* a model of it began running */
    int status;
    size_t bytes;
    struct conn_track *track;       /* the connection's (conn_guard.h), or NULL */
    size_t body_reserved;           /* budget bytes held for the body buffer */
    int over_budget;                /* the body did not fit the memory budget */
    int in_first_call;              /* inside the request's first callback */
    int must_close;                 /* framing unknown: answer now, then close */
    struct MHD_Response *deferred;  /* reply kept for a later callback (replies.h) */
    unsigned deferred_status;

    int is_post; /* simulate, compare or sweep: wants a body */
    api_kind kind;
    api_format format;
    char *body;
    size_t len, cap;
    int too_large;
    int prefer_async; /* sweep sent with Prefer: respond-async */
    char job_id[SWEEP_JOB_ID_LEN + 1]; /* GET .../result with --redis: its job (start_remote_result) */
    size_t discarded; /* bytes read and dropped after too_large */

    api_request req;
    int decoded;
    sim_result results[API_MAX_MODELS];
    int rc[API_MAX_MODELS];
    api_error errs[API_MAX_MODELS];
    job jobs[API_MAX_MODELS];
    atomic_int pending;
    atomic_int cancel;
    atomic_int done;
    atomic_int gate; /* see submit_and_suspend */
    api_response resp;
    int varies_by_encoding;   /* resp may be gzip'd (response_gzip.h) */
    int gzip_ok;              /* the client accepts gzip */
    int gzipped;              /* resp.body is a gzip stream */
    const char *resp_header;  /* one extra header for resp, or NULL */
    char resp_header_value[64];
    struct request_state *next, *prev; /* inflight list */
} request_state;

#endif
