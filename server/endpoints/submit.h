/*
 * submit.h - the one seam between a request and the work that answers it:
 * submit_and_suspend hands a request's pool items over and suspends its
 * connection; complete_async, called by whoever finishes the request,
 * resumes it.  Simulations, compares, sweeps and (with --redis) job
 * results all come through here.
 *
 * The suspend/resume gate: two parties must be past their step before the
 * connection is resumed: MHD's thread (it suspended the connection) and the
 * completer (the response is ready in rs->resp).  rs->gate starts at 2 and
 * each party decrements it; whoever brings it to 0 resumes, so a fast
 * worker can never resume a connection that is not suspended yet.  After
 * the resume, rs belongs to MHD's thread again and the completer must not
 * touch it.
 */
#ifndef MECANUM_SUBMIT_H
#define MECANUM_SUBMIT_H

#include "http/server_state.h"

/* One unit of pool work for a request: a model of a simulation, the
 * decoding of a sweep, a job result's rebuild.  The pool hands `item` back
 * to its work function, which casts it to this. */
typedef struct request_work {
    pool_item item; /* first */
    request_state *rs;
    int index;      /* which model, for a simulation */
} request_work;

/*
 * On MHD's thread: queues items[0..n-1] (all or none) as one batch of
 * rs->cost bytes for rs->client in the pool's fair queue, and suspends rs's
 * connection.  rs->deadline (t0 + --deadline) covers the wait and every
 * model: a request whose expected wait before it starts
 * (pool_estimate_wait, without the running work's guessed remainder)
 * already passes it is refused here.  The request's
 * id is its X-Request-Id header if that is of the form of queue_status.h;
 * any other value is ignored (the request has no id), never refused.
 * Returns 0, or with nothing queued and the connection not suspended:
 * -ETIME (cannot start in time), the pool's
 * -EAGAIN (full), -EDQUOT (the client's cap), -E2BIG (can never fit the
 * budget), -EPIPE (shut down), -ENOMEM.
 */
int submit_and_suspend(request_state *rs, pool_item **items, size_t n);

/* submit_and_suspend in two steps, for a request that may wait outside
 * the pool first (live_session.h).  On MHD's thread: sets rs's deadline,
 * opens its gate and fills *o for pool_submit_fair (the id copied to
 * id_buf, FQ_ID_MAX + 1 bytes); -ETIME as above, with nothing changed.
 * Then, once the batch is given to the pool or is sure to be (and
 * before any completer may see rs), submit_suspend suspends it. */
int submit_prepare(request_state *rs, pool_batch_opts *o, char *id_buf);
void submit_suspend(request_state *rs);

/* Seconds to put in Retry-After for a request like rs refused now: its
 * expected wait, at least 1, at most 120. */
unsigned retry_after_s(const request_state *rs);

/* On the completer's thread, with rs->resp ready: marks rs done and passes
 * the gate (see above).  rs must not be touched after. */
void complete_async(request_state *rs);

/* The 503 for a refused submission (rc, as submit_and_suspend's, or
 * -EUSERS: too many live sessions) and its Retry-After value; any thread. */
void refusal_error(request_state *rs, int rc, api_error *err, char *retry, size_t cap);

/* On MHD's thread: sends refusal_error's 503. */
enum MHD_Result refuse_full(request_state *rs, int rc);

#endif
