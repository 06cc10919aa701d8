/*
 * Strict framing over raw sockets (issue 23, defect 14;
 * server/http/strict_http.h): a NUL in a header line or in the request
 * target (raw or %00), a bare CR, an obs-fold, whitespace before a header's
 * colon or at the start of a line, a bare LF line end: each gets a JSON 400
 * naming the header (or "request-target"), and the connection is closed.  The same
 * requests written correctly are served (200), and a valid request after
 * each case too.  An X-Request-Id that is not of our form (65 characters,
 * a space) is ignored, not refused; ?id= of the queue lookup still is.
 */
#define _GNU_SOURCE /* strcasestr */
#include <poll.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/socket.h>
#include <unistd.h>

#include <curl/curl.h>

#include "check.h"
#include "http_client.h"
#include "http_expect.h"

#define BODY "{\"t_end\":1,\"samples\":3,\"torques\":{\"type\":\"constant\",\"values\":[0.05,0.25,-0.05,0.2]}}"
#define POST "POST /api/v1/simulate HTTP/1.1\r\nHost: x\r\nContent-Type: application/json\r\n"

/* Sends len raw bytes, reads what comes until close or 5 s; the status. */
static int exchange(int port, const char *data, size_t len, char *reply, size_t cap)
{
    int fd = raw_connect(NULL, port);
    if (fd < 0)
        return -1;
    (void)raw_send_all(fd, data, len);
    int st = raw_read_reply(fd, 5, reply, cap);
    close(fd);
    return st;
}

typedef struct bad_case {
    const char *what;
    const char *data; /* may hold NULs: len is sizeof - 1 */
    size_t len;
    const char *field;
} bad_case;

#define CASE(what, lit, field) {what, lit, sizeof lit - 1, field}
#define CL "Content-Length: 84\r\n"

static const bad_case bad[] = {
    CASE("NUL in Content-Length, last", POST "Content-Length: 84\0 5\r\n\r\n" BODY, "Content-Length"),
    CASE("NUL in a value, not last", POST "X-A: 1\0zz\r\n" CL "\r\n" BODY, "X-A"),
    CASE("NUL right after the colon", POST "X-A:\0 1\r\n" CL "\r\n" BODY, "X-A"),
    CASE("NUL before the line end", POST "X-A: 1\0\r\n" CL "\r\n" BODY, "X-A"),
    CASE("bare CR in a value", POST "X-A: a\rb\r\n" CL "\r\n" BODY, "X-A"),
    CASE("bare CR as a line end", POST "X-A: a\r" CL "\r\n" BODY, "X-A"),
    CASE("obs-fold, space", POST "X-A: a\r\n b\r\n" CL "\r\n" BODY, NULL),
    CASE("obs-fold, tab", POST "X-A: a\r\n\tb c\r\n" CL "\r\n" BODY, NULL),
    CASE("obs-fold of the last header", POST CL " 0\r\n\r\n" BODY, NULL),
    CASE("space before the colon", POST "Content-Length : 84\r\n\r\n" BODY, NULL),
    CASE("tab before the colon", POST "Content-Length\t: 84\r\n\r\n" BODY, NULL),
    CASE("space before another colon", POST "X-A : 1\r\n" CL "\r\n" BODY, NULL),
    CASE("whitespace before the first header", "POST /api/v1/simulate HTTP/1.1\r\n Host: x\r\n" CL
                                               "Content-Type: application/json\r\n\r\n" BODY, NULL),
    CASE("bare LF line end", POST "X-A: 1\n" CL "\r\n" BODY, NULL),
    CASE("%00 in the path", "GET /index.html%00.png HTTP/1.1\r\nHost: x\r\n\r\n", "request-target"),
    CASE("raw NUL in the path", "GET /index.html\0.png HTTP/1.1\r\nHost: x\r\n\r\n", "request-target"),
    CASE("%00 in the query", "GET /api/v1/queue?id=ab%00cd HTTP/1.1\r\nHost: x\r\n\r\n", "request-target"),
};

static const bad_case good[] = {
    CASE("the same, correct", POST CL "\r\n" BODY, NULL),
    CASE("OWS around a value", POST "X-A: \t 1 \t\r\n" CL "\r\n" BODY, NULL),
    CASE("an empty value", POST "X-A:\r\n" CL "\r\n" BODY, NULL),
    CASE("a query", "GET /api/v1/queue?id=ab-c HTTP/1.1\r\nHost: x\r\nConnection: close\r\n\r\n", NULL),
    CASE("%25 in the path", "GET /nothing%2500.png HTTP/1.1\r\nHost: x\r\nConnection: close\r\n\r\n", NULL),
};

static void test_refused(int port)
{
    char reply[8192];
    for (size_t i = 0; i < sizeof bad / sizeof bad[0]; i++) {
        int st = exchange(port, bad[i].data, bad[i].len, reply, sizeof reply);
        char want_field[96] = "";
        if (bad[i].field)
            snprintf(want_field, sizeof want_field, "\"field\":\"%s\"", bad[i].field);
        int ok = st == 400 && strstr(reply, "\"code\":\"bad_request\"") && strstr(reply, want_field) &&
                 strcasestr(reply, "\r\nConnection: close\r\n");
        if (!ok)
            fprintf(stderr, "%s: got %d, want a JSON 400%s%s, closing: %.300s\n", bad[i].what, st,
                    bad[i].field ? " naming " : "", bad[i].field ? bad[i].field : "", reply);
        CHECK(ok);
        expect_reply(port, "GET", "/healthz", NULL, NULL, 200, NULL);
    }
    for (size_t i = 0; i < sizeof good / sizeof good[0]; i++) {
        int st = exchange(port, good[i].data, good[i].len, reply, sizeof reply);
        int want = strstr(good[i].data, "nothing") ? 404 : 200;
        if (st != want)
            fprintf(stderr, "%s: got %d, want %d: %.300s\n", good[i].what, st, want, reply);
        CHECK(st == want);
    }
}

/* An X-Request-Id not of our form is not the client's fault: served. */
static void test_foreign_request_id(int port)
{
    char long_id[96] = "X-Request-Id: ";
    memset(long_id + strlen(long_id), 'x', 65);
    const char *ids[] = {long_id, "X-Request-Id: a b", "X-Request-Id: no/slash",
                         "X-Request-Id: 0f8fad5b-d9cb-469f-a165-70867728950e", NULL};
    for (size_t i = 0; ids[i]; i++) {
        const char *h[] = {"Content-Type: application/json", ids[i], NULL};
        if (!expect_reply(port, "POST", "/api/v1/simulate", BODY, h, 200, NULL))
            fprintf(stderr, "  with %.40s\n", ids[i]);
    }
    /* a lookup by id is a question about the id: still 400 */
    expect_reply(port, "GET", "/api/v1/queue?id=bad!", NULL, NULL, 400, "invalid_value");
}

int main(int argc, char **argv)
{
    if (argc < 2) {
        fprintf(stderr, "usage: test_strict_http SERVER_BINARY\n");
        return 2;
    }
    curl_global_init(CURL_GLOBAL_ALL);
    test_server s;
    const char *args[] = {"--quiet", NULL};
    CHECK(server_spawn(&s, argv[1], args) == 0);
    test_refused(s.port);
    test_foreign_request_id(s.port);
    CHECK(server_terminate(&s) == 0);
    curl_global_cleanup();
    return check_summary("test_strict_http");
}
