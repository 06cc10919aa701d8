/* metrics.c - see metrics.h. */
#include "metrics.h"

#include "model/build_info.h"

#include <stdatomic.h>

static const char *const ep_names[EP_COUNT] = {
    "simulate", "compare", "sweep", "jobs", "models", "presets", "limits", "openapi",
    "healthz", "readyz", "metrics", "static", "other", "queue", "characterize",
};
/* Every status the server's handlers send (api/openapi.json); any other is
 * counted as status="other" */
static const int statuses[] = {200, 202, 204, 304, 400, 404, 405, 409, 413, 414,
                               415, 422, 431, 499, 500, 501, 503, 504};
#define NSTATUS (sizeof statuses / sizeof statuses[0])
/* Simulation wall-time buckets, seconds. */
static const double buckets[] = {0.001, 0.0025, 0.005, 0.01, 0.025, 0.05, 0.1,
                                 0.25, 0.5, 1, 2.5, 5, 10, 30};
#define NBUCKET (sizeof buckets / sizeof buckets[0])

static atomic_ullong requests[EP_COUNT][NSTATUS + 1]; /* last: any other status */
static atomic_ullong sim_bucket[NBUCKET + 1], sim_count, sim_steps, rejected, abandoned;
static atomic_ullong sim_micros; /* sum of wall time in microseconds */

void metrics_init(void)
{
    for (int e = 0; e < EP_COUNT; e++)
        for (size_t s = 0; s <= NSTATUS; s++)
            atomic_init(&requests[e][s], 0);
    for (size_t b = 0; b <= NBUCKET; b++)
        atomic_init(&sim_bucket[b], 0);
    atomic_init(&sim_count, 0);
    atomic_init(&sim_steps, 0);
    atomic_init(&rejected, 0);
    atomic_init(&sim_micros, 0);
}

void metrics_count_request(metrics_endpoint ep, int status)
{
    if ((unsigned)ep >= EP_COUNT)
        ep = EP_OTHER;
    size_t s = 0;
    while (s < NSTATUS && statuses[s] != status)
        s++;
    atomic_fetch_add_explicit(&requests[ep][s], 1, memory_order_relaxed);
}

void metrics_observe_simulation(double seconds, long steps)
{
    size_t b = 0;
    while (b < NBUCKET && seconds > buckets[b])
        b++;
    atomic_fetch_add_explicit(&sim_bucket[b], 1, memory_order_relaxed);
    atomic_fetch_add_explicit(&sim_count, 1, memory_order_relaxed);
    atomic_fetch_add_explicit(&sim_steps, (unsigned long long)(steps > 0 ? steps : 0),
                              memory_order_relaxed);
    atomic_fetch_add_explicit(&sim_micros, (unsigned long long)(seconds * 1e6),
                              memory_order_relaxed);
}

void metrics_count_rejected(void)
{
    atomic_fetch_add_explicit(&rejected, 1, memory_order_relaxed);
}

static atomic_ullong body_bytes;

void metrics_count_body_bytes(size_t n)
{
    atomic_fetch_add_explicit(&body_bytes, n, memory_order_relaxed);
}

void metrics_count_abandoned(void)
{
    atomic_fetch_add_explicit(&abandoned, 1, memory_order_relaxed);
}

/* One constant gauge whose labels say which SUNDIALS was linked. */
static void write_build_info(outbuf *b)
{
    const build_info *bi = build_info_get();
    outbuf_printf(b,
                  "# HELP mecanum_build_info The linked SUNDIALS: version, build, optimised.\n"
                  "# TYPE mecanum_build_info gauge\n"
                  "mecanum_build_info{sundials=\"%s\",sundials_build=\"%s\",sundials_optimised=\"%s\"} 1\n",
                  bi->sundials_version, bi->sundials_build, bi->sundials_optimised);
}

void metrics_write(outbuf *b, unsigned long queued, unsigned long busy, unsigned long workers)
{
    outbuf_puts(b, "# HELP mecanum_http_requests_total HTTP requests by endpoint and status; one refused before "
                   "routing (a malformed or ambiguous head, a transfer coding, an address over its connection cap) "
                   "counts as endpoint=\"other\".\n"
                   "# TYPE mecanum_http_requests_total counter\n");
    for (int e = 0; e < EP_COUNT; e++)
        for (size_t s = 0; s <= NSTATUS; s++) {
            unsigned long long v = atomic_load_explicit(&requests[e][s], memory_order_relaxed);
            if (!v)
                continue;
            if (s < NSTATUS)
                outbuf_printf(b, "mecanum_http_requests_total{endpoint=\"%s\",status=\"%d\"} %llu\n",
                              ep_names[e], statuses[s], v);
            else
                outbuf_printf(b, "mecanum_http_requests_total{endpoint=\"%s\",status=\"other\"} %llu\n",
                              ep_names[e], v);
        }
    outbuf_puts(b, "# HELP mecanum_simulation_seconds Wall time of one model's simulation.\n"
                   "# TYPE mecanum_simulation_seconds histogram\n");
    unsigned long long cum = 0;
    for (size_t i = 0; i <= NBUCKET; i++) {
        cum += atomic_load_explicit(&sim_bucket[i], memory_order_relaxed);
        if (i < NBUCKET)
            outbuf_printf(b, "mecanum_simulation_seconds_bucket{le=\"%g\"} %llu\n", buckets[i], cum);
        else
            outbuf_printf(b, "mecanum_simulation_seconds_bucket{le=\"+Inf\"} %llu\n", cum);
    }
    outbuf_printf(b, "mecanum_simulation_seconds_sum %.6f\n",
                  (double)atomic_load_explicit(&sim_micros, memory_order_relaxed) * 1e-6);
    outbuf_printf(b, "mecanum_simulation_seconds_count %llu\n",
                  atomic_load_explicit(&sim_count, memory_order_relaxed));
    outbuf_printf(b,
                  "# HELP mecanum_solver_steps_total Integrator steps taken.\n"
                  "# TYPE mecanum_solver_steps_total counter\n"
                  "mecanum_solver_steps_total %llu\n"
                  "# HELP mecanum_rejected_total Requests and sweeps refused with 503 before any work started: queue full, "
                  "over the memory budget, past their deadline in the queue, this client's queue or sweep cap, "
                  "too many sweeps, Redis unreachable, shutting down (not too_many_connections: "
                  "mecanum_connections_closed_total).\n"
                  "# TYPE mecanum_rejected_total counter\n"
                  "mecanum_rejected_total %llu\n"
                  "# HELP mecanum_requests_abandoned_total Requests whose client hung up while they "
                  "waited; their work, if any was left, was stopped.\n"
                  "# TYPE mecanum_requests_abandoned_total counter\n"
                  "mecanum_requests_abandoned_total %llu\n"
                  "# HELP mecanum_queue_depth Simulations waiting for a worker.\n"
                  "# TYPE mecanum_queue_depth gauge\n"
                  "mecanum_queue_depth %lu\n"
                  "# HELP mecanum_workers_busy Workers running a simulation.\n"
                  "# TYPE mecanum_workers_busy gauge\n"
                  "mecanum_workers_busy %lu\n"
                  "# HELP mecanum_workers Worker threads.\n"
                  "# TYPE mecanum_workers gauge\n"
                  "mecanum_workers %lu\n",
                  atomic_load_explicit(&sim_steps, memory_order_relaxed),
                  atomic_load_explicit(&rejected, memory_order_relaxed),
                  atomic_load_explicit(&abandoned, memory_order_relaxed), queued, busy, workers);
    write_build_info(b);
}

void metrics_write_sweeps(outbuf *b, unsigned long active, unsigned long kept)
{
    outbuf_printf(b,
                  "# HELP mecanum_sweeps_active Sweeps queued or running.\n"
                  "# TYPE mecanum_sweeps_active gauge\n"
                  "mecanum_sweeps_active %lu\n"
                  "# HELP mecanum_sweep_jobs_kept Asynchronous sweep jobs held in memory.\n"
                  "# TYPE mecanum_sweep_jobs_kept gauge\n"
                  "mecanum_sweep_jobs_kept %lu\n",
                  active, kept);
}

void metrics_write_warm_cache(outbuf *b, const warm_cache_stats *w)
{
    outbuf_printf(b,
                  "# HELP mecanum_warm_cache_cap_bytes Bytes the workers may keep warm between requests, all together.\n"
                  "# TYPE mecanum_warm_cache_cap_bytes gauge\n"
                  "mecanum_warm_cache_cap_bytes %zu\n"
                  "# HELP mecanum_warm_cache_idle_bytes Bytes kept mapped for the next requests.\n"
                  "# TYPE mecanum_warm_cache_idle_bytes gauge\n"
                  "mecanum_warm_cache_idle_bytes %zu\n"
                  "# HELP mecanum_warm_cache_lent_bytes Bytes of the caches' blocks held by requests or replies being sent.\n"
                  "# TYPE mecanum_warm_cache_lent_bytes gauge\n"
                  "mecanum_warm_cache_lent_bytes %zu\n"
                  "# HELP mecanum_warm_cache_hits_total Big blocks served from warm memory.\n"
                  "# TYPE mecanum_warm_cache_hits_total counter\n"
                  "mecanum_warm_cache_hits_total %llu\n"
                  "# HELP mecanum_warm_cache_misses_total Big blocks mapped fresh.\n"
                  "# TYPE mecanum_warm_cache_misses_total counter\n"
                  "mecanum_warm_cache_misses_total %llu\n"
                  "# HELP mecanum_warm_cache_released_bytes_total Bytes given back to the OS (over the cap).\n"
                  "# TYPE mecanum_warm_cache_released_bytes_total counter\n"
                  "mecanum_warm_cache_released_bytes_total %llu\n",
                  w->cap, w->idle_bytes, w->lent_bytes, w->hits, w->misses, w->released_bytes);
}

static const char *const conn_event_names[CONN_EVENT_COUNT] = {
    "per_address_limit", "header_timeout", "idle_timeout", "slow_upload", "slow_download", "evicted",
    "table_full",
};
static atomic_ullong conn_events[CONN_EVENT_COUNT];
static const unsigned library_statuses[] = {400, 413, 414, 431, 500, 505};
#define NLIBRARY (sizeof library_statuses / sizeof library_statuses[0])
static atomic_ullong library_replies[NLIBRARY + 1]; /* last: any other status */

void metrics_count_conn_event(metrics_conn_event e)
{
    if ((unsigned)e < CONN_EVENT_COUNT)
        atomic_fetch_add_explicit(&conn_events[e], 1, memory_order_relaxed);
}

void metrics_count_library_reply(unsigned status)
{
    size_t i = 0;
    while (i < NLIBRARY && library_statuses[i] != status)
        i++;
    atomic_fetch_add_explicit(&library_replies[i], 1, memory_order_relaxed);
}

void metrics_write_connections(outbuf *b, unsigned long open)
{
    outbuf_puts(b, "# HELP mecanum_connections_closed_total Connections the server refused or dropped, by reason.\n"
                   "# TYPE mecanum_connections_closed_total counter\n");
    for (int e = 0; e < CONN_EVENT_COUNT; e++)
        outbuf_printf(b, "mecanum_connections_closed_total{reason=\"%s\"} %llu\n", conn_event_names[e],
                      atomic_load_explicit(&conn_events[e], memory_order_relaxed));
    outbuf_puts(b, "# HELP mecanum_http_library_replies_total Error replies libmicrohttpd sent itself "
                   "(the request never reached the server's handler).\n"
                   "# TYPE mecanum_http_library_replies_total counter\n");
    for (size_t i = 0; i <= NLIBRARY; i++) {
        unsigned long long v = atomic_load_explicit(&library_replies[i], memory_order_relaxed);
        if (i < NLIBRARY)
            outbuf_printf(b, "mecanum_http_library_replies_total{status=\"%u\"} %llu\n", library_statuses[i], v);
        else
            outbuf_printf(b, "mecanum_http_library_replies_total{status=\"other\"} %llu\n", v);
    }
    outbuf_printf(b, "# HELP mecanum_connections_open Open client connections.\n"
                     "# TYPE mecanum_connections_open gauge\n"
                     "mecanum_connections_open %lu\n", open);
}

void metrics_write_uploads(outbuf *b, const upload_share_stats *st)
{
    outbuf_printf(b,
                  "# HELP mecanum_upload_share_limit_bytes Bytes past 64 kB that all request bodies may hold.\n"
                  "# TYPE mecanum_upload_share_limit_bytes gauge\nmecanum_upload_share_limit_bytes %zu\n"
                  "# HELP mecanum_upload_share_per_address_bytes Of them, what the bodies of one address may hold.\n"
                  "# TYPE mecanum_upload_share_per_address_bytes gauge\nmecanum_upload_share_per_address_bytes %zu\n"
                  "# HELP mecanum_upload_share_used_bytes Bytes past 64 kB request bodies hold now.\n"
                  "# TYPE mecanum_upload_share_used_bytes gauge\nmecanum_upload_share_used_bytes %zu\n"
                  "# HELP mecanum_upload_share_refusals_total Body growths refused for an address's or all bodies' "
                  "share (answered 503 busy).\n"
                  "# TYPE mecanum_upload_share_refusals_total counter\nmecanum_upload_share_refusals_total %llu\n"
                  "# HELP mecanum_request_body_bytes_total Bytes of request bodies read, kept or discarded.\n"
                  "# TYPE mecanum_request_body_bytes_total counter\nmecanum_request_body_bytes_total %llu\n",
                  st->limit, st->per_address, st->used, st->refusals,
                  atomic_load_explicit(&body_bytes, memory_order_relaxed));
}

void metrics_write_preemptions(outbuf *b, unsigned long long n)
{
    outbuf_printf(b, "# HELP mecanum_pool_preemptions_total Items a worker ran in place of a paused item "
                     "of a client holding more than its share of the workers.\n"
                     "# TYPE mecanum_pool_preemptions_total counter\nmecanum_pool_preemptions_total %llu\n", n);
}
