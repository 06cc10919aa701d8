/*
 * request_body.h - collecting a POST body on MHD's thread.
 *
 * The body grows in rs->body (doubling, at most max_body bytes).  A body
 * over max_body, or the body of a request answered already (a deferred
 * reply, replies.h), is dropped but still read, without storing it, so
 * that the client sees its 413 (415, 404, 405) rather than a reset and the
 * connection stays usable; past DISCARD_LIMIT read bytes the connection is
 * closed instead.  The buffer's bytes are reserved from the memory budget
 * (budget.h) as it grows and released with it; a body that does not fit
 * is discarded like an oversized one and answered 503 busy.
 */
#ifndef MECANUM_REQUEST_BODY_H
#define MECANUM_REQUEST_BODY_H

#include "server_state.h"

/* Most bytes of an oversized body we read and drop before closing. */
#define DISCARD_LIMIT ((size_t)16 << 20)

/* Takes the n bytes MHD handed over.  Returns MHD_YES to go on reading,
 * MHD_NO to close the connection (out of memory, or discarded too much). */
enum MHD_Result body_take(request_state *rs, const char *data, size_t n);

/* Frees the body (after decoding: bounds memory per request). */
void body_release(request_state *rs);

#endif
