/*
 * X-Live-Session (issue 25 item 1, endpoints/live_session.h), over real
 * sockets from several loopback addresses (the fair queue's clients):
 *
 *  1. A queued predecessor is answered 409 superseded as soon as its
 *     successor arrives, while the worker is still busy with another
 *     client's work; the successor is answered 200 after it.
 *  2. A running heavy predecessor (seconds of solver work) is stopped
 *     within a short bound of its successor's arrival and answered 409;
 *     mecanum_live_superseded_total{phase="running"} counts each, and
 *     mecanum_live_running_max stays 1 (the successor waits for the
 *     predecessor to let go of its worker).
 *  3. Another client's request with the same session value is not
 *     cancelled: both are answered 200.
 *  4. X-Live-Session elsewhere than POST simulate/compare, malformed or
 *     twice: 400 bad_request naming it.
 *  5. Memory: one client's sessions stop at --client-live-sessions, all at
 *     --live-sessions (503 busy past them), and a session is freed with its
 *     last request (mecanum_live_sessions back to 0).
 *
 * Waits are on /metrics or on the replies themselves, never on sleeps.
 *
 * Usage: test_live SERVER_BINARY
 */
#define _GNU_SOURCE
#include <poll.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include <curl/curl.h>

#include "check.h"
#include "http_client.h"
#include "sanitizer.h"

static const char *binary;

#define SUPERSEDED(phase) "mecanum_live_superseded_total{phase=\"" phase "\"}"

/* One exact-model run of seconds of solver work (a 1 kHz sine caps the
 * step: about 4 s unloaded for t_end 300, many times that under a
 * sanitizer); stopped by a successor or a hang-up long before. */
static const char HEAVY[] = "{\"model\":\"exact\",\"t_end\":300,\"samples\":3,\"torques\":{\"type\":\"sine\","
                            "\"amplitude\":[0.1,0.1,0.1,0.1],\"frequency\":[1000,1000,1000,1000]}}";
/* The same over t_end 20: a fraction of a second, to be run to its end. */
static const char MEDIUM[] = "{\"model\":\"exact\",\"t_end\":20,\"samples\":3,\"torques\":{\"type\":\"sine\","
                             "\"amplitude\":[0.1,0.1,0.1,0.1],\"frequency\":[1000,1000,1000,1000]}}";
/* What the page sends while dragging: three models, 201 samples. */
static const char LIVE[] = "{\"models\":[\"exact\",\"approximate\",\"approximate_nonholonomic\"],\"t_end\":5,"
                           "\"samples\":201,\"torques\":{\"type\":\"constant\",\"values\":[0.05,0.25,-0.05,0.2]}}";

/* A stopped run answers within one solver check of its cancel flag
 * (milliseconds); the bound is for a loaded machine and the sanitizers.
 * Without the sessions the predecessor ran its whole t_end (seconds). */
#define STOP_WITHIN_S (TEST_UNDER_SANITIZER ? 2.0 : 1.0)

/* POSTs body to path from address src, with X-Live-Session: session
 * unless NULL; the fd to read the reply from, or -1. */
static int post_from(const char *src, int port, const char *path, const char *session, const char *body)
{
    char head[512];
    char live[128] = "";
    if (session)
        snprintf(live, sizeof live, "X-Live-Session: %s\r\n", session);
    const int n = snprintf(head, sizeof head, "POST %s HTTP/1.1\r\nHost: x\r\nConnection: close\r\nContent-Type: "
                           "application/json\r\nContent-Length: %zu\r\n%s\r\n", path, strlen(body), live);
    int fd = raw_connect(src, port);
    if (fd >= 0 && (raw_send_all(fd, head, (size_t)n) != 0 || raw_send_all(fd, body, strlen(body)) != 0)) {
        close(fd);
        fd = -1;
    }
    return fd;
}

/* 1 if a reply (or the close) is readable on fd now. */
static int answered(int fd)
{
    struct pollfd p = {.fd = fd, .events = POLLIN};
    return poll(&p, 1, 0) == 1;
}

/* The reply on fd (closed after): its status, 0 if none within timeout_s;
 * *superseded 1 if its error code is superseded. */
static int reply_of(int fd, double timeout_s, int *superseded)
{
    static char buf[1 << 20];
    buf[0] = '\0';
    const int st = fd >= 0 ? raw_read_reply(fd, timeout_s, buf, sizeof buf) : 0;
    if (fd >= 0)
        close(fd);
    if (superseded)
        *superseded = strstr(buf, "\"code\":\"superseded\"") != NULL;
    return st;
}

/* A heavy run from another client holding the only worker. */
static int blocker_open(int port)
{
    const int fd = post_from("127.0.4.99", port, "/api/v1/simulate", NULL, HEAVY);
    CHECK(fd >= 0);
    CHECK(http_metric_await_at_least(port, "mecanum_workers_busy", 1, 10) >= 1);
    return fd;
}

/* ---- 1. a queued predecessor ---- */

static void test_queued(void)
{
    test_server s;
    const char *args[] = {"--workers", "1", "--preempt", "0", "--quiet", NULL};
    CHECK(server_spawn(&s, binary, args) == 0);
    const int blocker = blocker_open(s.port);
    const int first = post_from("127.0.4.1", s.port, "/api/v1/compare", "drag-1", LIVE);
    CHECK(http_metric_await_at_least(s.port, "mecanum_queue_depth", 3, 10) >= 3); /* its three models wait */
    const int second = post_from("127.0.4.1", s.port, "/api/v1/compare", "drag-1", LIVE);
    int sup = 0;
    const int st1 = reply_of(first, 10, &sup);
    const long busy = http_metric(s.port, "mecanum_workers_busy");
    const int blocked = !answered(blocker) && !answered(second); /* nothing else was answered meanwhile */
    const long depth = http_metric(s.port, "mecanum_queue_depth");
    printf("# queued: first %d (superseded %d) while %ld worker busy, queue %ld; second waits %d\n", st1, sup, busy,
           depth, blocked);
    CHECK(st1 == 409 && sup);
    CHECK(busy == 1 && blocked);
    CHECK(depth == 3); /* the first's models left the queue, the second's are in it */
    close(blocker); /* its work stops (--cancel-on-hangup): the second runs */
    CHECK(reply_of(second, 30, &sup) == 200 && !sup);
    CHECK(http_metric(s.port, SUPERSEDED("queued")) == 1);
    CHECK(http_metric(s.port, SUPERSEDED("running")) == 0);
    CHECK(http_metric(s.port, "mecanum_live_requests_total") == 2);
    CHECK(server_terminate(&s) == 0);
}

/* ---- 2. a running predecessor ---- */

static void test_running(void)
{
    enum { ROUNDS = 4 };
    test_server s;
    const char *args[] = {"--workers", "2", "--quiet", NULL};
    CHECK(server_spawn(&s, binary, args) == 0);
    int stopped = 0, served = 0;
    double worst = 0;
    for (int k = 0; k < ROUNDS; k++) {
        /* a heavy run; odd rounds a compare of it and two light models */
        const int heavy = post_from("127.0.4.2", s.port, "/api/v1/simulate", "slider", HEAVY);
        CHECK(http_metric_await_at_least(s.port, "mecanum_live_running", 1, 10) == 1); /* it runs */
        const double t0 = http_mono_s();
        const int next = post_from("127.0.4.2", s.port, k % 2 ? "/api/v1/compare" : "/api/v1/simulate", "slider",
                                   k % 2 ? LIVE : MEDIUM);
        int sup = 0;
        const int st = reply_of(heavy, 60, &sup);
        const double secs = http_mono_s() - t0;
        stopped += st == 409 && sup && secs < STOP_WITHIN_S;
        worst = secs > worst ? secs : worst;
        const int st2 = reply_of(next, 60, &sup);
        served += st2 == 200 && !sup;
        if (st != 409 || st2 != 200)
            printf("# round %d: predecessor %d after %.3f s, successor %d\n", k, st, secs, st2);
    }
    const long running = http_metric(s.port, SUPERSEDED("running"));
    const long most = http_metric(s.port, "mecanum_live_running_max");
    printf("# running: %d of %d heavy predecessors stopped within %.1f s (slowest %.3f s), %d successors served; "
           "superseded running %ld, running max %ld\n", stopped, ROUNDS, STOP_WITHIN_S, worst, served, running, most);
    CHECK(stopped == ROUNDS && served == ROUNDS);
    CHECK(running == ROUNDS);
    CHECK(most == 1);
    CHECK(http_metric_await_at_most(s.port, "mecanum_live_sessions", 0, 10) == 0);
    CHECK(server_terminate(&s) == 0);
}

/* ---- 3. another client, the same value ---- */

static void test_other_client(void)
{
    test_server s;
    const char *args[] = {"--workers", "2", "--quiet", NULL};
    CHECK(server_spawn(&s, binary, args) == 0);
    const int mine = post_from("127.0.4.3", s.port, "/api/v1/simulate", "same", MEDIUM);
    CHECK(http_metric_await_at_least(s.port, "mecanum_live_running", 1, 10) == 1);
    const int theirs = post_from("127.0.4.4", s.port, "/api/v1/compare", "same", LIVE);
    int sup_theirs = 0, sup_mine = 0;
    const int st_theirs = reply_of(theirs, 60, &sup_theirs);
    const int st_mine = reply_of(mine, 60, &sup_mine);
    printf("# other client: same value from two addresses: %d and %d\n", st_mine, st_theirs);
    CHECK(st_mine == 200 && !sup_mine);
    CHECK(st_theirs == 200 && !sup_theirs);
    CHECK(http_metric(s.port, SUPERSEDED("queued")) == 0 && http_metric(s.port, SUPERSEDED("running")) == 0);
    CHECK(server_terminate(&s) == 0);
}

/* ---- 4. bad headers ---- */

/* The request from 127.0.4.5 with extra header lines: 400 naming the header. */
static void expect_400(int port, const char *method, const char *path, const char *headers, const char *body)
{
    static char reply[1 << 16];
    char lines[512];
    snprintf(lines, sizeof lines, "%s%s", headers,
             body ? "Content-Type: application/json\r\nContent-Length: 0\r\n" : "");
    const int st = raw_request_from("127.0.4.5", port, method, path, lines, reply, sizeof reply);
    const int named = strstr(reply, "\"code\":\"bad_request\"") && strstr(reply, "\"field\":\"X-Live-Session\"");
    if (st != 400 || !named)
        fprintf(stderr, "%s %s with %s: %d %.300s\n", method, path, headers, st, reply);
    CHECK(st == 400 && named);
}

static void test_bad_headers(void)
{
    test_server s;
    const char *args[] = {"--quiet", NULL};
    CHECK(server_spawn(&s, binary, args) == 0);
    char long_value[128] = "X-Live-Session: ";
    memset(long_value + strlen(long_value), 'a', 65);
    strcat(long_value, "\r\n");
    const char *const bad[] = {"X-Live-Session: \r\n", "X-Live-Session: a b\r\n", "X-Live-Session: a.b\r\n",
                               "X-Live-Session: \xc3\xa9t\xc3\xa9\r\n", long_value,
                               "X-Live-Session: a\r\nX-Live-Session: b\r\n"};
    for (size_t i = 0; i < sizeof bad / sizeof bad[0]; i++) {
        expect_400(s.port, "POST", "/api/v1/simulate", bad[i], "");
        expect_400(s.port, "POST", "/api/v1/compare", bad[i], "");
    }
    const char ok[] = "X-Live-Session: ok_1-A\r\n";
    expect_400(s.port, "GET", "/api/v1/models", ok, NULL);
    expect_400(s.port, "GET", "/", ok, NULL);
    expect_400(s.port, "GET", "/metrics", ok, NULL);
    expect_400(s.port, "POST", "/api/v1/sweep", ok, "");
    expect_400(s.port, "POST", "/api/v1/characterize", ok, "");
    expect_400(s.port, "GET", "/api/v1/simulate", ok, NULL);
    /* 64 characters is the longest allowed: served */
    char max_value[80];
    memset(max_value, 'Z', 64);
    max_value[64] = '\0';
    int sup = 0;
    CHECK(reply_of(post_from("127.0.4.5", s.port, "/api/v1/simulate", max_value, MEDIUM), 60, &sup) == 200);
    CHECK(http_metric(s.port, "mecanum_live_requests_total") == 1);
    CHECK(server_terminate(&s) == 0);
}

/* ---- 5. memory ---- */

static void test_bounds(void)
{
    enum { PER_CLIENT = 4, TOTAL = 6, SEQUENTIAL = 200 };
    test_server s;
    const char *args[] = {"--workers", "1", "--preempt", "0", "--client-live-sessions", "4", "--live-sessions", "6",
                          "--quiet", NULL};
    CHECK(server_spawn(&s, binary, args) == 0);
    const int blocker = blocker_open(s.port);
    int a[PER_CLIENT], b[2], refused = 0;
    char name[32];
    for (int i = 0; i < PER_CLIENT + 2; i++) { /* client A: two past its cap */
        snprintf(name, sizeof name, "a%d", i);
        const int fd = post_from("127.0.4.6", s.port, "/api/v1/compare", name, LIVE);
        if (i < PER_CLIENT)
            a[i] = fd;
        else
            refused += reply_of(fd, 10, NULL) == 503;
    }
    CHECK(http_metric(s.port, "mecanum_live_sessions") == PER_CLIENT);
    for (int i = 0; i < 3; i++) { /* client B: its third is past the total */
        snprintf(name, sizeof name, "b%d", i);
        const int fd = post_from("127.0.4.7", s.port, "/api/v1/compare", name, LIVE);
        if (i < 2)
            b[i] = fd;
        else
            refused += reply_of(fd, 10, NULL) == 503;
    }
    CHECK(http_metric(s.port, "mecanum_live_sessions") == TOTAL);
    /* a session that exists takes a new request at the cap: its predecessor is superseded */
    const int again = post_from("127.0.4.6", s.port, "/api/v1/compare", "a0", LIVE);
    int sup = 0;
    CHECK(reply_of(a[0], 10, &sup) == 409 && sup);
    const long sessions = http_metric(s.port, "mecanum_live_sessions");
    const long refusals = http_metric(s.port, "mecanum_live_refused_total");
    close(blocker);
    int served = reply_of(again, 60, NULL) == 200;
    for (int i = 1; i < PER_CLIENT; i++)
        served += reply_of(a[i], 60, NULL) == 200;
    for (int i = 0; i < 2; i++)
        served += reply_of(b[i], 60, NULL) == 200;
    const long after = http_metric_await_at_most(s.port, "mecanum_live_sessions", 0, 30);
    /* many sessions one after another: each is freed with its request */
    int seq_ok = 0;
    for (int i = 0; i < SEQUENTIAL; i++) {
        snprintf(name, sizeof name, "seq%d", i);
        seq_ok += reply_of(post_from("127.0.4.6", s.port, "/api/v1/compare", name, LIVE), 30, NULL) == 200;
    }
    const long at_end = http_metric_await_at_most(s.port, "mecanum_live_sessions", 0, 30);
    printf("# bounds: caps %d per client, %d in all: %d refused (counter %ld), %ld sessions at the cap, %d served "
           "after, %ld left; %d of %d sessions one after another served, %ld left\n",
           PER_CLIENT, TOTAL, refused, refusals, sessions, served, after, seq_ok, SEQUENTIAL, at_end);
    CHECK(refused == 3 && refusals == 3);
    CHECK(sessions == TOTAL);
    CHECK(served == 1 + (PER_CLIENT - 1) + 2);
    CHECK(after == 0);
    CHECK(seq_ok == SEQUENTIAL && at_end == 0);
    CHECK(server_terminate(&s) == 0);
}

int main(int argc, char **argv)
{
    if (argc < 2) {
        fprintf(stderr, "usage: test_live SERVER_BINARY\n");
        return 2;
    }
    binary = argv[1];
    curl_global_init(CURL_GLOBAL_ALL);
    test_queued();
    test_running();
    test_other_client();
    test_bad_headers();
    test_bounds();
    curl_global_cleanup();
    return check_summary("test_live");
}
