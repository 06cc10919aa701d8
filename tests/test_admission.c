/*
 * One admission path (issue 23, item 1), over real sockets: every kind of
 * reply body over the tracked size (64 kB, http/replies.h) and every pool
 * submission is seen by the memory budget (mecanum_budget_used_bytes and
 * _peak_bytes on /metrics), and a reader that takes none of a reply is
 * dropped by the slow-download rule within one --rate-window.
 *
 *  1. Static files: a file sent from its descriptor and a gzip'd one sent
 *     from the shared cache hold budget while a slow reader holds them; the
 *     reader is dropped within one window and the budget comes back; a
 *     budget smaller than the block still serves the page.
 *  2. API replies: a synchronous sweep's grid is counted (the peak reaches
 *     its length), and a slow reader of it is dropped although the sockets
 *     hold all of it; a compare reply larger than the sockets is held in
 *     the budget until its slow reader is dropped.
 *  3. A job's result (in memory): counted when sent, refused 503 busy when
 *     the budget cannot hold it, a slow reader dropped.
 *  4. Sweep points: a point of a 50000-sample base holds at least its two
 *     models' results in the budget while it runs; a sweep whose point can
 *     never fit the budget is refused 503 over_budget.
 *
 * Waits are on /metrics (http_metric_await_*), never blind sleeps.
 *
 * Usage: test_admission SERVER_BINARY
 */
#include <arpa/inet.h>
#include <errno.h>
#include <netinet/in.h>
#include <fcntl.h>
#include <poll.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <unistd.h>

#include "check.h"
#include "http_client.h"
#include "../model/simulate.h"

static const char *binary;

#define CLOSED(reason) "mecanum_connections_closed_total{reason=\"" reason "\"}"
#define USED "mecanum_budget_used_bytes"
#define PEAK "mecanum_budget_peak_bytes"
/* The rule under test: 100 kB/s over 1 s, so a reader that takes nothing
 * is below it from the start.  The watchdog looks every quarter window, so
 * a drop comes within window + one tick of the reply starting; the slack
 * below is for a loaded machine and the sanitizers. */
#define WINDOW_S 1.0
#define DROP_WITHIN_S (WINDOW_S + 1.0)
#define BLOCK (64 * 1024) /* MHD's copy block of a tracked reply (replies.c) */

/* Sends a request on a new connection with a small receive buffer and
 * reads nothing: the reply waits in the server.  The fd, or -1. */
static int slow_request(int port, const char *method, const char *path, const char *headers, const char *body)
{
    const int fd = socket(AF_INET, SOCK_STREAM, 0);
    int rcvbuf = 4096; /* before connect: the window is negotiated then */
    setsockopt(fd, SOL_SOCKET, SO_RCVBUF, &rcvbuf, sizeof rcvbuf);
    struct sockaddr_in a = {.sin_family = AF_INET, .sin_port = htons((uint16_t)port)};
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    if (fd < 0 || connect(fd, (struct sockaddr *)&a, sizeof a) != 0) {
        if (fd >= 0)
            close(fd);
        return -1;
    }
    char head[1024];
    const size_t blen = body ? strlen(body) : 0;
    int n = snprintf(head, sizeof head, "%s %s HTTP/1.1\r\nHost: x\r\n%s", method, path, headers ? headers : "");
    if (body)
        n += snprintf(head + n, sizeof head - (size_t)n, "Content-Type: application/json\r\nContent-Length: %zu\r\n", blen);
    n += snprintf(head + n, sizeof head - (size_t)n, "\r\n");
    if (raw_send_all(fd, head, (size_t)n) != 0 || (body && raw_send_all(fd, body, blen) != 0)) {
        close(fd);
        return -1;
    }
    return fd;
}

/*
 * A reader of `path` that reads nothing after the reply's first bytes: it
 * is dropped within DROP_WITHIN_S of them and the budget falls back to 0.
 * held_at_least > 0: a reply larger than the sockets hold, for which the
 * budget holds at least that many bytes meanwhile and the reader gets less
 * than `length` bytes; 0: one the sockets take whole (the rule goes on
 * until the peer has it, conn_guard.h).
 */
static void slow_reader_dropped(int port, const char *what, const char *method, const char *path,
                                const char *headers, const char *body, long held_at_least, long length)
{
    const long before = http_metric(port, CLOSED("slow_download"));
    const int fd = slow_request(port, method, path, headers, body);
    CHECK(fd >= 0);
    /* the window starts with the reply: its first bytes reach the socket */
    struct pollfd first = {.fd = fd, .events = POLLIN};
    CHECK(poll(&first, 1, 60000) == 1);
    const double t0 = http_mono_s();
    long held = -1;
    if (held_at_least > 0)
        held = http_metric_await_at_least(port, USED, held_at_least, 10);
    const long dropped = http_metric_await_at_least(port, CLOSED("slow_download"), before + 1, 10);
    const double took = http_mono_s() - t0;
    const long got = raw_drain_until_closed(fd, 10);
    const long used = http_metric_await_at_most(port, USED, 0, 10);
    printf("# %s: budget %ld bytes while held (at least %ld expected), dropped %.2f s after its first byte "
           "(within %.1f s), %ld of %ld bytes read, budget %ld after\n", what, held, held_at_least, took,
           DROP_WITHIN_S, got, length, used);
    if (held_at_least > 0) /* larger than the sockets: cut before its end */
        CHECK(held >= held_at_least && got >= 0 && got < length);
    else /* all of it in the sockets already: the drop frees the connection */
        CHECK(got >= 0);
    CHECK(dropped == before + 1);
    CHECK(took <= DROP_WITHIN_S);
    CHECK(used == 0);
    close(fd);
}

/* ---- 1. static files ---- */

/* n pseudo-random bytes: compress to about 3/4 as hex text, not at all raw. */
static int write_file(const char *path, size_t n, int hex)
{
    FILE *f = fopen(path, "wb");
    if (!f)
        return -1;
    unsigned long long x = 88172645463325252ULL;
    for (size_t i = 0; i < n; i++) {
        x ^= x << 13, x ^= x >> 7, x ^= x << 17;
        fputc(hex ? "0123456789abcdef"[x & 15] : (int)(x & 255), f);
    }
    return fclose(f);
}

static void test_static(void)
{
    char dir[] = "/tmp/admission_static_XXXXXX";
    CHECK(mkdtemp(dir) != NULL);
    char js[128], png[128];
    snprintf(js, sizeof js, "%s/big.js", dir);
    snprintf(png, sizeof png, "%s/big.png", dir);
    const long size = 8L << 20; /* far more than the sockets hold */
    CHECK(write_file(js, (size_t)size, 1) == 0 && write_file(png, (size_t)size, 0) == 0);
    test_server s;
    const char *args[] = {"--static", dir, "--min-rate", "100000", "--rate-window", "1", "--quiet", NULL};
    CHECK(server_spawn(&s, binary, args) == 0);
    CHECK(http_metric(s.port, USED) == 0);
    /* plain, from the file: the budget holds MHD's copy block */
    slow_reader_dropped(s.port, "static file (plain)", "GET", "/big.png", NULL, NULL, BLOCK, size);
    /* gzip'd at start, sent from the shared cache: the same */
    slow_reader_dropped(s.port, "static file (gzip, shared)", "GET", "/big.js", "Accept-Encoding: gzip\r\n", NULL,
                        BLOCK, size / 2);
    /* the cache is shared, not copied: a full read is the gzip stream, twice over */
    http_reply a, b;
    const char *gz[] = {"Accept-Encoding: gzip", NULL};
    CHECK(http_request(s.port, "GET", "/big.js", NULL, gz, &a) == 0 && a.status == 200);
    CHECK(http_request(s.port, "GET", "/big.js", NULL, gz, &b) == 0 && b.status == 200);
    CHECK(a.len == b.len && a.len > 0 && a.len < (size_t)size && memcmp(a.body, b.body, a.len) == 0);
    http_reply_free(&a);
    http_reply_free(&b);
    CHECK(http_metric_await_at_most(s.port, USED, 0, 10) == 0);
    CHECK(server_terminate(&s) == 0);
    /* a budget smaller than one block: the page still loads (the block is
     * counted past the limit, replies.h), and the count comes back */
    const char *tiny[] = {"--static", dir, "--memory-budget", "32768", "--quiet", NULL};
    CHECK(server_spawn(&s, binary, tiny) == 0);
    CHECK(http_request(s.port, "GET", "/big.png", NULL, NULL, &a) == 0);
    printf("# static file under a 32768-byte budget: %ld, %zu bytes\n", a.status, a.len);
    CHECK(a.status == 200 && a.len == (size_t)size);
    http_reply_free(&a);
    CHECK(http_metric_await_at_most(s.port, USED, 0, 10) == 0);
    CHECK(server_terminate(&s) == 0);
    unlink(js);
    unlink(png);
    rmdir(dir);
}

/* ---- 2. and 3.: a sweep's grid, synchronous and as a job ---- */

/* 3000 points of a tiny base: a grid of about 130 kB, over the tracked size. */
static char grid_body[512];

static void make_grid_body(void)
{
    snprintf(grid_body, sizeof grid_body,
             "{\"base\":{\"t_end\":0.01,\"samples\":2,\"torques\":{\"type\":\"constant\",\"values\":[0.05,0.25,-0.05,0.2]}},"
             "\"parameters\":[{\"path\":\"/torques/values/0\",\"from\":-0.1,\"to\":0.1,\"steps\":60},"
             "{\"path\":\"/torques/values/1\",\"from\":0.1,\"to\":0.3,\"steps\":50}],\"metric\":\"final_position\"}");
}

/* A compare of three models at 40000 samples: a reply of about 15 MB. */
static const char big_compare[] =
    "{\"models\":[\"exact\",\"approximate\",\"approximate_nonholonomic\"],\"torques\":{\"type\":"
    "\"constant\",\"values\":[0.05,0.25,-0.05,0.2]},\"t_end\":2,\"samples\":40000}";

static void test_api_reply(void)
{
    test_server s;
    const char *args[] = {"--workers", "2", "--sweep-sync-points", "4000", "--min-rate", "100000",
                          "--rate-window", "1", "--quiet", NULL};
    CHECK(server_spawn(&s, binary, args) == 0);
    http_reply r;
    CHECK(http_post_json(s.port, "/api/v1/sweep", grid_body, &r) == 0 && r.status == 200);
    const long len = (long)r.len;
    http_reply_free(&r);
    const long peak = http_metric(s.port, PEAK);
    printf("# synchronous sweep: a %ld-byte grid; budget peak %ld bytes\n", len, peak);
    CHECK(len > BLOCK);
    CHECK(peak >= len); /* the reply was counted while it was held */
    CHECK(http_metric_await_at_most(s.port, USED, 0, 10) == 0);
    /* smaller than the sockets hold: MHD is done with it at once, but the rule
     * holds until the reader has taken it (conn_guard.h) */
    slow_reader_dropped(s.port, "synchronous sweep's grid", "POST", "/api/v1/sweep", NULL, grid_body, 0, len);
    /* a reply larger than the sockets: held (and counted) until its reader is dropped */
    slow_reader_dropped(s.port, "compare reply", "POST", "/api/v1/compare", NULL, big_compare, 4 * BLOCK, 10L << 20);
    CHECK(server_terminate(&s) == 0);
}

/* POSTs the grid as a job and waits for it to finish; 0 with its result's path. */
static int run_job(int port, char *result, size_t cap)
{
    const char *async[] = {"Prefer: respond-async", "Content-Type: application/json", NULL};
    http_reply r;
    char loc[128] = "";
    int ok = http_request(port, "POST", "/api/v1/sweep", grid_body, async, &r) == 0 && r.status == 202 &&
             http_header(&r, "Location", loc, sizeof loc) == 0;
    http_reply_free(&r);
    if (!ok || http_metric_await_at_most(port, "mecanum_sweeps_active", 0, 120) != 0) {
        fprintf(stderr, "run_job: %ld %s\n", r.status, loc);
        return -1;
    }
    snprintf(result, cap, "%s/result", loc);
    return 0;
}

static void test_job_result(void)
{
    test_server s;
    const char *args[] = {"--workers", "2", "--min-rate", "100000", "--rate-window", "1", "--quiet", NULL};
    CHECK(server_spawn(&s, binary, args) == 0);
    char path[160];
    CHECK(run_job(s.port, path, sizeof path) == 0);
    CHECK(http_metric_await_at_most(s.port, USED, 0, 10) == 0);
    const long peak_before = http_metric(s.port, PEAK);
    http_reply r;
    CHECK(http_request(s.port, "GET", path, NULL, NULL, &r) == 0 && r.status == 200);
    const long len = (long)r.len;
    http_reply_free(&r);
    const long peak = http_metric(s.port, PEAK);
    printf("# job result: %ld bytes; budget peak %ld before it, %ld after\n", len, peak_before, peak);
    CHECK(len > BLOCK);
    CHECK(peak >= len && peak > peak_before);
    slow_reader_dropped(s.port, "job result", "GET", path, NULL, NULL, 0, len);
    CHECK(server_terminate(&s) == 0);

    /* a budget that cannot hold the result: 503 busy, not an unseen copy.
     * The grid's body (about 30 kB to decode) and its points fit; the
     * result (len bytes and MHD's block) does not. */
    char budget[32];
    snprintf(budget, sizeof budget, "%ld", len + BLOCK / 2);
    const char *small[] = {"--workers", "2", "--memory-budget", budget, "--quiet", NULL};
    CHECK(server_spawn(&s, binary, small) == 0);
    CHECK(run_job(s.port, path, sizeof path) == 0);
    CHECK(http_request(s.port, "GET", path, NULL, NULL, &r) == 0);
    char code[64];
    printf("# job result under a %s-byte budget: %ld %s\n", budget, r.status, http_error_code(&r, code, sizeof code));
    CHECK(r.status == 503 && strcmp(code, "busy") == 0);
    http_reply_free(&r);
    CHECK(server_terminate(&s) == 0);
}

/* ---- 4. sweep points ---- */

#define POINT_SAMPLES 50000
static const char point_body[] =
    "{\"base\":{\"t_end\":1,\"samples\":50000,\"torques\":{\"type\":\"constant\",\"values\":[0.05,0.25,-0.05,0.2]}},"
    "\"parameters\":[{\"path\":\"/robot/m0\",\"values\":[2,3]}],\"metric\":\"final_position\"}";

static void test_sweep_points(void)
{
    /* what a point holds at least: its two models' results (model/simulate.h) */
    const long results = (long)(sim_result_bytes(DYN_EXACT, POINT_SAMPLES) + sim_result_bytes(DYN_APPROXIMATE, POINT_SAMPLES));
    test_server s;
    const char *args[] = {"--workers", "1", "--quiet", NULL};
    CHECK(server_spawn(&s, binary, args) == 0);
    const char *async[] = {"Prefer: respond-async", "Content-Type: application/json", NULL};
    http_reply r;
    CHECK(http_request(s.port, "POST", "/api/v1/sweep", point_body, async, &r) == 0 && r.status == 202);
    http_reply_free(&r);
    const long held = http_metric_await_at_least(s.port, USED, results, 60);
    CHECK(http_metric_await_at_most(s.port, "mecanum_sweeps_active", 0, 120) == 0);
    const long after = http_metric_await_at_most(s.port, USED, 0, 10);
    printf("# sweep point of %d samples: budget %ld bytes while it ran (its results alone: %ld), %ld after\n",
           POINT_SAMPLES, held, results, after);
    CHECK(held >= results);
    CHECK(after == 0);
    CHECK(server_terminate(&s) == 0);

    /* a budget below one point's results: refused up front, naming the budget */
    char budget[32];
    snprintf(budget, sizeof budget, "%ld", results / 2);
    const char *small[] = {"--workers", "1", "--memory-budget", budget, "--quiet", NULL};
    CHECK(server_spawn(&s, binary, small) == 0);
    CHECK(http_request(s.port, "POST", "/api/v1/sweep", point_body, async, &r) == 0);
    char code[64];
    printf("# the same sweep under a %s-byte budget: %ld %s\n", budget, r.status, http_error_code(&r, code, sizeof code));
    CHECK(r.status == 503 && strcmp(code, "over_budget") == 0);
    http_reply_free(&r);
    CHECK(server_terminate(&s) == 0);
}

int main(int argc, char **argv)
{
    if (argc < 2) {
        fprintf(stderr, "usage: %s SERVER_BINARY\n", argv[0]);
        return 2;
    }
    binary = argv[1];
    make_grid_body();
    test_static();
    test_api_reply();
    test_job_result();
    test_sweep_points();
    return check_summary("test_admission");
}
