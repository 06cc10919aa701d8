/*
 * simulations.h - POST /api/v1/simulate and /api/v1/compare once the body
 * is in: decode on MHD's thread, one pool job per model, and the worker
 * that finishes the last model encodes the response and completes the
 * request (submit.h).  Running requests are kept on the server's inflight
 * list so that shutdown can cancel them.
 */
#ifndef MECANUM_SIMULATIONS_H
#define MECANUM_SIMULATIONS_H

#include "http/server_state.h"

/* On MHD's thread with rs->body complete: answers a decoding error at once,
 * or submits the models and suspends the connection. */
enum MHD_Result start_simulation(request_state *rs);

/* Asks every in-flight simulation to stop (its models answer "cancelled"). */
void simulations_cancel_all(server *s);

#endif
