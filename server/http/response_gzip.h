/*
 * response_gzip.h - gzip for the API's prepared replies (simulate, compare,
 * synchronous sweeps; JSON and CSV), under the memory budget.
 *
 * Who: the thread that encoded rs->resp (the worker that finished the last
 * model, or the sweep dispatcher), before it resumes the connection, so a
 * 165 MB reply is never compressed on MHD's thread.  MHD's thread only
 * reads the client's Accept-Encoding (response_gzip_wanted) and adds the
 * headers (response_gzip_headers).
 *
 * Memory: one reservation per response buffer (budget.h).  While both
 * buffers exist, the identity body's reservation (rs->reserved: the
 * encoder's bound, or nothing for a sweep's grid) is joined by one for the
 * gzip buffer and zlib's state (gzip_peak_bytes); when the compressed body
 * is ready the identity body is freed and what is held shrinks to the
 * compressed buffer's size, which is released when its last byte is sent.
 * If the gzip reservation does not fit the budget now, the identity body is
 * sent: the client asked for gzip, it did not require it.
 *
 * A kept job's result is compressed once, when the job finishes, on the
 * sweep dispatcher (sweep_jobs.c); GET .../result picks the copy.  With
 * --redis the result is rebuilt at each GET on a worker, and compressed
 * there by response_gzip_apply like any reply (sweep_endpoints.c).
 */
#ifndef MECANUM_RESPONSE_GZIP_H
#define MECANUM_RESPONSE_GZIP_H

#include "server_state.h"

/* On MHD's thread, when the request's headers are in: notes whether the
 * client accepts gzip and the server allows it (--api-gzip; rs->gzip_ok)
 * and that the reply varies with it. */
void response_gzip_wanted(request_state *rs);

/* On the encoding thread: compresses rs->resp's body if the client accepts
 * it, it is worth it (GZIP_MIN_BYTES) and the budget has room (above). */
void response_gzip_apply(request_state *rs);

/* On MHD's thread: Vary and Content-Encoding for rs's reply. */
void response_gzip_headers(const request_state *rs, struct MHD_Response *r);

#endif
