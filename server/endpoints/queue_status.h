/*
 * queue_status.h - what the scheduler reports: GET /api/v1/queue for the
 * page (polled while a request waits) and the budget and fair-queue gauges
 * of GET /metrics.
 *
 * GET /api/v1/queue: {"waiting": N, "running": M, "drain_per_s": R,
 *   "est_wait_s": W} - requests (batches) not started, models and points
 *   running, batches finished per busy second recently (0: not measured
 *   yet), and the expected wait of a new light request from the asking
 *   client in fair order (pool_estimate_wait).
 *
 * GET /api/v1/queue?id=ID adds "request": {"id", "waiting": true, "ahead":
 *   K, "est_wait_s": W} for the asker's own request sent with
 *   `X-Request-Id: ID` and still waiting: K batches fair order starts
 *   before it (pool_request_place, fair_queue.h's fq_place says what is
 *   exact), or {"id", "waiting": false} when no request of this client with
 *   that id waits (running, answered, or never sent).  The id is looked up
 *   among the asking client's own requests only.  Nothing is kept per id:
 *   the id lives in the waiting batch and goes with it.
 *
 * Request ids (X-Request-Id on a POST, ?id= here): 1 to QUEUE_ID_MAX
 *   characters of [A-Za-z0-9_-]; anything else is refused with 400
 *   naming the header or the parameter.
 *
 * Threads: any; each call takes the pool's and the budget's locks in turn
 * (never together).
 */
#ifndef MECANUM_QUEUE_STATUS_H
#define MECANUM_QUEUE_STATUS_H

#include "api/outbuf.h"
#include "sched/budget.h"
#include "sched/pool.h"

#include "sched/fair_queue.h"

#define QUEUE_ID_MAX FQ_ID_MAX

/* 1 if id is a valid request id (above), else 0. */
int queue_id_valid(const char *id);

/* id: the ?id= parameter, valid or NULL. */
void queue_status_write_json(outbuf *b, pool *p, const char *client, const char *id);

/* mecanum_budget_{limit,used,peak}_bytes, mecanum_budget_refusals_total,
 * mecanum_queue_waiting_requests, mecanum_queue_drain_per_second. */
void queue_metrics_write(outbuf *b, pool *p, budget *bud);

#endif
