/*
 * metrics.h - counters for GET /metrics (Prometheus text format).
 *
 * All counters are atomics updated from any thread without a lock; the
 * exposition reads them one by one, so a scrape is not a consistent snapshot
 * across counters (Prometheus does not need one).
 */
#ifndef MECANUM_METRICS_H
#define MECANUM_METRICS_H

#include "api/outbuf.h"
#include "upload_share.h"
#include "sched/warm_cache.h"

typedef enum metrics_endpoint {
    EP_SIMULATE, EP_COMPARE, EP_SWEEP, EP_JOBS, EP_MODELS, EP_PRESETS, EP_LIMITS, EP_OPENAPI,
    EP_HEALTHZ, EP_READYZ, EP_METRICS, EP_STATIC, EP_OTHER, EP_QUEUE, EP_CHARACTERIZE, EP_COUNT
} metrics_endpoint;

void metrics_init(void);
void metrics_count_request(metrics_endpoint ep, int status);
/* One simulation (one model) that ran, with its wall time and solver steps. */
void metrics_observe_simulation(double seconds, long steps);
void metrics_count_rejected(void);
/* A request whose client hung up while it waited; its work, if any was left, was stopped. */
void metrics_count_abandoned(void);
/* n bytes of a request body were read (kept or discarded). */
void metrics_count_body_bytes(size_t n);
/* What the connection layer refused or dropped, each counted once. */
typedef enum metrics_conn_event {
    CONN_REFUSED_PER_ADDRESS, /* over --per-ip-limit: answered 503 too_many_connections */
    CONN_DROPPED_HEADERS,     /* headers not complete within --header-timeout */
    CONN_DROPPED_IDLE,        /* keep-alive connection idle past --connection-timeout */
    CONN_DROPPED_SLOW_UPLOAD, /* body slower than --min-rate over --rate-window */
    CONN_DROPPED_SLOW_DOWNLOAD, /* response read slower than --min-rate */
    CONN_EVICTED,             /* furthest behind the rate, closed to admit a new one (conn_guard.h) */
    CONN_REFUSED_FULL,        /* a new one, closed at once: the table was full and its address held
                               * at least as many as the one that would have made room */
    CONN_EVENT_COUNT
} metrics_conn_event;
void metrics_count_conn_event(metrics_conn_event e);
/* A reply libmicrohttpd sent itself (414, 431, 400 for a malformed request...). */
void metrics_count_library_reply(unsigned status);
/* Appends the connection-layer counters and the open-connection gauge. */
void metrics_write_connections(outbuf *b, unsigned long open);
/* Items the pool ran in place of a paused one (pool_yield, pool.h). */
void metrics_write_preemptions(outbuf *b, unsigned long long n);
/* The request bodies' share of the budget (upload_share.h). */
void metrics_write_uploads(outbuf *b, const upload_share_stats *st);

/* Appends the sweep gauges: sweeps queued or running, job records kept. */
void metrics_write_sweeps(outbuf *b, unsigned long active, unsigned long kept);

/* The workers' warm caches (sched/warm_cache.h). */
void metrics_write_warm_cache(outbuf *b, const warm_cache_stats *w);
/* Appends the exposition; queue depth and busy workers are passed in. */
void metrics_write(outbuf *b, unsigned long queued, unsigned long busy, unsigned long workers);

#endif
