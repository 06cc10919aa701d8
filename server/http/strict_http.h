/*
 * strict_http.h - the request-head checks libmicrohttpd 0.9.75 does not make.
 *
 * Measured against 0.9.75 (tests/test_strict_http.c): it refuses a NUL in
 * a header name and bytes after the HTTP version itself (its own 400), but
 * it truncates a header value or the request target at a NUL, whether raw
 * or %00 (`Content-Length: 99\0 5` is read as 99, `/index.html%00.png` as
 * /index.html); it keeps a bare CR inside a value (and so swallows the next
 * line into it when a bare CR ends one); it appends an obs-fold line to the
 * header's name; it keeps whitespace before the colon as part of the name
 * (`Content-Length : 5` is no Content-Length); and it takes a bare LF as a
 * line end.  Each is a request-smuggling hazard behind a proxy that reads
 * the line otherwise (RFC 9112 2.2, 5.1, 5.2), so each gets a 400.
 *
 * 0.9.75 parses the head in place in its read buffer, so a header line that
 * holds only "name:", OWS, the value, OWS and CRLF leaves the next name at
 * exactly the value's end + 2, and the head ends 4 bytes after the last
 * value (MHD_CONNECTION_INFO_REQUEST_HEADER_SIZE).  Anything else on a line
 * (a NUL and what follows it, a folded line, a bare-LF line end) moves the
 * next name: the check compares positions only and reads no byte outside
 * the names and values MHD hands out.  Not seen: a NUL that is the very
 * last byte of a value ended by a bare LF (it truncates nothing).  The raw
 * request target is seen in MHD_OPTION_URI_LOG_CALLBACK, before MHD
 * decodes it; its length and any %00 are kept in the connection's track
 * until the headers are in.
 *
 * Threads: MHD's thread only.  No lock, no allocation.
 */
#ifndef MECANUM_STRICT_HTTP_H
#define MECANUM_STRICT_HTTP_H

#include <microhttpd.h>

/* MHD_OPTION_URI_LOG_CALLBACK: notes the raw target; returns NULL (no
 * request context yet). */
void *strict_http_uri_log(void *cls, const char *uri, struct MHD_Connection *c);

typedef struct strict_http_problem {
    const char *field;   /* a header's name, "request-target" */
    size_t field_len;
    const char *message;
} strict_http_problem;

/* On a request's first callback (method, url, version as MHD passed them):
 * 1 if the head is well formed; 0 with *p filled if not. */
int strict_http_check(struct MHD_Connection *c, const char *method, const char *url, const char *version,
                      strict_http_problem *p);

#endif
