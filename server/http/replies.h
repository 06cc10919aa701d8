/*
 * replies.h - queueing a response on MHD's thread: the common headers
 * (type, X-Served-By, nosniff, CORS, no-store for the API, Retry-After on
 * every 503) and the JSON error body.  Every function records rs->status and rs->bytes for the
 * access log and the metrics, and must run on MHD's thread with the
 * connection not suspended.
 *
 * When a reply is queued matters (libmicrohttpd 0.9.75): a response queued
 * in a request's first callback makes MHD skip the body and close the
 * connection after the reply.  For a GET that costs keep-alive; for a POST
 * whose body is still coming (clients without Expect: 100-continue send it
 * whole before reading) the client meets a reset instead of our 413/415/
 * 404/405.  So a reply made in the first callback is kept (rs->deferred)
 * and queued on the next callback, after MHD has read the body, which the
 * request's callbacks discard meanwhile (request_body.h bounds how much).
 * It is queued at once, closing the connection, when the client waits for
 * it (Expect: 100-continue), when the body is known to be longer than the
 * discard bound, or when the framing is unknown (rs->must_close).
 *
 * One sender for every body (send_owned, send_prepared, static files):
 * a body of 64 kB or more is handed to MHD through a reader that reports
 * its progress to the connection guard, so the slow-download rule
 * (conn_guard.h) sees every kind of reply, and it holds a budget
 * reservation (budget.h) of what it keeps in memory (its own buffer, unless
 * shared, and MHD's copy block) until MHD frees it: sent, or the
 * connection dropped.  A body of its own made on MHD's thread (a GET, a
 * kept job result) is admitted against the budget there and answered 503
 * busy when it does not fit; a reply of work the pool admitted takes over
 * the request's reservation (rs->reserved) and is counted even past the
 * limit, since its memory is held already; so is a static file's copy
 * block (its bytes are shared or on disk; one block per connection at
 * most), so the page loads while the workers fill the budget.  Smaller
 * bodies are sent as MHD takes them, outside both rules.
 */
#ifndef MECANUM_REPLIES_H
#define MECANUM_REPLIES_H

#include "server_state.h"

/* Queues r (taken) now, or keeps it for the next callback (see above). */
enum MHD_Result reply_queue(request_state *rs, unsigned status, struct MHD_Response *r);
/* Queues the kept reply; on a later callback only. */
enum MHD_Result reply_send_deferred(request_state *rs);
/* Frees a kept reply that was never queued (connection closed first). */
void reply_drop_deferred(request_state *rs);

/* A 503 without a Retry-After of its own gets this one (send_owned), so
 * every 503 says when to retry. */
#define RETRY_AFTER_DEFAULT_S "2"

/* A response for `body` (len bytes of bulk memory, taken, also on
 * failure), through the one sender above.  Returns 0 with *out, -EAGAIN
 * (the budget cannot hold it now: reply_busy) or -ENOMEM. */
int reply_create(request_state *rs, char *body, size_t len, struct MHD_Response **out);
/* 503 busy: the budget cannot hold the reply now. */
enum MHD_Result reply_busy(request_state *rs);

/*
 * The response for a 304.  libmicrohttpd 0.9.75 puts a Content-Length on
 * every 304: the response's size (0 for an empty buffer, which RFC 9110
 * 8.6 forbids unless the 200 was empty too), or, for an unknown size,
 * Transfer-Encoding: chunked, or none at the cost of closing the
 * connection.  So a 304 is made with the size of the body the 200 to the
 * same request would carry (the encoding it would use), which 8.6 allows,
 * and MHD sends the head only.
 */
struct MHD_Response *reply_not_modified(uint64_t len_of_200);

/* Content-Type (unless type is NULL: a 304, which RFC 9110 15.4.5 says
 * should not carry representation metadata), X-Served-By, nosniff and,
 * when configured, CORS. */
void reply_add_common_headers(const server *s, struct MHD_Response *r, const char *type);

/* Queues `body` (len bytes of bulk memory, model/bulk.h; ownership passes here, also on
 * failure) with `status` and one optional extra header. */
enum MHD_Result send_owned(request_state *rs, int status, const char *type, char *body, size_t len,
                           const char *extra_name, const char *extra_value);
/* A static file's body for MHD: the file fd of len bytes, or, when gz is
 * not NULL, the cached gzip stream gz (a reference, sent without a copy;
 * fd is closed).  Both pass to the response, also on failure.  Returns 0
 * with *out or -ENOMEM (a static reply is never refused by the budget:
 * see above). */
int reply_file_response(request_state *rs, int fd, size_t len, const static_gz *gz, struct MHD_Response **out);

/* Queues the contents of b (emptied). */
enum MHD_Result send_buf(request_state *rs, int status, const char *type, outbuf *b,
                         const char *extra_name, const char *extra_value);
/* A JSON error {"error":{"code","message"}}. */
enum MHD_Result send_error(request_state *rs, int status, const char *code, const char *message,
                           const char *extra_name, const char *extra_value);
enum MHD_Result send_api_error(request_state *rs, const api_error *e);
/* The answer to a CORS preflight (OPTIONS): 204 with the allowed methods. */
enum MHD_Result send_preflight(request_state *rs);
/* Sends rs->resp, the response a worker or the sweep dispatcher prepared. */
enum MHD_Result send_prepared(request_state *rs);

#endif
