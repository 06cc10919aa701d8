/*
 * http_client.h - for the integration tests: start the real mecanum-server
 * on an ephemeral port (--port 0 --port-file), talk to it with libcurl over
 * loopback, stop it with SIGTERM and collect its exit status.
 */
#ifndef MECANUM_HTTP_CLIENT_H
#define MECANUM_HTTP_CLIENT_H

#include <stddef.h>
#include <sys/types.h>

typedef struct test_server {
    pid_t pid;
    int port;
    char port_file[64];
} test_server;

/* Starts `binary` with args (NULL-terminated) plus --port 0 --port-file;
 * waits until it listens. Returns 0 or -1. */
int server_spawn(test_server *s, const char *binary, const char *const *args);
/* SIGTERM, wait; returns the exit status (or -1 on a signal death). */
int server_terminate(test_server *s);

typedef struct http_reply {
    long status;
    char *body;    /* NUL-terminated; free with http_reply_free */
    size_t len;
    char headers[4096];
    double seconds;
    int curl_code; /* CURLcode of the transfer: 0 when a reply arrived */
} http_reply;

/* method "GET"/"POST"/...; body may be NULL; extra_headers NULL-terminated
 * or NULL.  Returns 0 when a reply arrived (any status), -1 on a transport
 * error. */
int http_request(int port, const char *method, const char *path, const char *body,
                 const char *const *extra_headers, http_reply *r);
/* POST JSON with Content-Type: application/json. */
int http_post_json(int port, const char *path, const char *body, http_reply *r);
void http_reply_free(http_reply *r);
/* The "error.code" of a JSON error reply, copied into buf; "(none)" if the
 * body has none.  Returns buf. */
const char *http_error_code(const http_reply *r, char *buf, size_t cap);
/* GET /metrics and the value of the sample line "name value"; -1 if absent
 * or unreachable. */
long http_metric(int port, const char *name);
/* Waits for an event the server counts: polls /metrics every 10 ms, for at
 * most limit_s, until `name` is at least `at_least` (or, for the second, is
 * present and at most `at_most`).  Returns the last value read (-1 if none),
 * and says on stderr when the wait ran out. */
long http_metric_await_at_least(int port, const char *name, long at_least, double limit_s);
long http_metric_await_at_most(int port, const char *name, long at_most, double limit_s);
/* Case-insensitive header lookup in r->headers; copies the value. */
int http_header(const http_reply *r, const char *name, char *value, size_t cap);

/* CLOCK_MONOTONIC in seconds. */
double http_mono_s(void);

/* Raw sockets, for what libcurl will not do.  A TCP connection to
 * 127.0.0.1:port from source address src (NULL: any); the fd or -1. */
int raw_connect(const char *src, int port);
/* Sends all of data; 0, or -1 if the server stopped reading or reset. */
int raw_send_all(int fd, const char *data, size_t len);
/* Reads one HTTP reply (head + Content-Length body) into buf (NUL-ended).
 * Returns its status, 0 if the connection closed or timed out first. */
int raw_read_reply(int fd, double timeout_s, char *buf, size_t cap);
/* `method path` from source address src with extra header lines (each
 * ending "\r\n"; NULL: none) and Connection: close: the reply's status (0
 * if none), the reply into reply. */
int raw_request_from(const char *src, int port, const char *method, const char *path, const char *headers,
                     char *reply, size_t cap);
/* Reads fd until the server closes it; the bytes read, or -1 if it
 * stayed open for timeout_s. */
long raw_drain_until_closed(int fd, double timeout_s);
/* `tries` POSTs of the JSON body to path from src, one connection each,
 * each answered within timeout_s: how many got 200 within limit_s; the
 * slowest answer's seconds into *worst.  A light client's view of a
 * server busy with someone else's work. */
int raw_post_tries(const char *src, int port, const char *path, const char *body, int tries, double limit_s,
                   double timeout_s, double *worst);

#endif
