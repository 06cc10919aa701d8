/*
 * metrics.h - counters for GET /metrics (Prometheus text format).
 *
 * All counters are atomics updated from any thread without a lock; the
 * exposition reads them one by one, so a scrape is not a consistent snapshot
 * across counters (Prometheus does not need one).
 */
#ifndef MECANUM_METRICS_H
#define MECANUM_METRICS_H

#include "../api/outbuf.h"

typedef enum metrics_endpoint {
    EP_SIMULATE, EP_COMPARE, EP_SWEEP, EP_JOBS, EP_MODELS, EP_PRESETS, EP_LIMITS, EP_OPENAPI,
    EP_HEALTHZ, EP_READYZ, EP_METRICS, EP_STATIC, EP_OTHER, EP_COUNT
} metrics_endpoint;

void metrics_init(void);
void metrics_count_request(metrics_endpoint ep, int status);
/* One simulation (one model) that ran, with its wall time and solver steps. */
void metrics_observe_simulation(double seconds, long steps);
void metrics_count_rejected(void);
/* Appends the sweep gauges: sweeps queued or running, job records kept. */
void metrics_write_sweeps(outbuf *b, unsigned long active, unsigned long kept);
/* Appends the exposition; queue depth and busy workers are passed in. */
void metrics_write(outbuf *b, unsigned long queued, unsigned long busy, unsigned long workers);

#endif
