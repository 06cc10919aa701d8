/*
 * Deadlines and estimates over real sockets (issue 23, defects 5 and 7):
 *
 *  1. A synchronous sweep's --deadline counts from its arrival, also when
 *     its decode waited in the queue: with one worker held by a compare
 *     for 1.5 s after the sweep arrived, the sweep (one point of ~3 s) is
 *     answered by its deadline of 3 s from arrival, not 3 s after its
 *     decode started (with a 200 at ~4.5 s).
 *  2. GET /api/v1/queue's est_wait_s counts running work: while the only
 *     worker runs a ~3 s compare and nothing waits, the expected wait
 *     of a new request is never 0, and at its largest it is of the order
 *     of the real wait.
 *  1b. The same for an asynchronous job and --job-deadline: it ends
 *     (failed, deadline_exceeded) by 3 s from its arrival, not 3 s after
 *     its decode started.
 *  3. A sweep's estimate is its own (defect 6): after a heavy synchronous
 *     sweep is refused as hopeless (96 points of ~0.3 s, --deadline 10), a
 *     light one (96 points of a few ms) on the idle server is served 200,
 *     not refused with the heavy sweep's time per point.
 *
 * The waits are on /metrics or on replies; the one timed hold (1.5 s) is
 * the scenario itself: how long the sweep's decode must wait.
 */
#include <poll.h>
#include <pthread.h>
#include <stdatomic.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include <cjson/cJSON.h>
#include <curl/curl.h>

#include "check.h"
#include "http_client.h"
#include "http_expect.h"

static const char *binary;

/* three models of ~1 s of solver work each, unloaded (a 1 kHz sine caps the step) */
#define SLOW_BASE "{\"models\":[\"exact\",\"approximate\",\"approximate_nonholonomic\"],\"t_end\":70,\"samples\":3," \
                  "\"torques\":{\"type\":\"sine\",\"amplitude\":[0.1,0.1,0.1,0.1],\"frequency\":[1000,1000,1000,1000]}}"
#define LIGHT "{\"torques\":{\"type\":\"constant\",\"values\":[0.05,0.25,-0.05,0.2]},\"t_end\":1,\"samples\":11}"
/* 96 points of a ~0.3 s compare (unloaded; several seconds under TSan on a
 * loaded machine, still under the 10 s deadline, so that it is timed), and
 * 96 points of a few ms each: at the heavy one's point time, ~29 s */
#define OMEGAS "[0,0.01,0.02,0.03,0.04,0.05,0.06,0.07,0.08,0.09,0.1,0.11]"
#define XS "[0,1,2,3,4,5,6,7]"
#define HEAVY_SWEEP "{\"base\":{\"models\":[\"exact\",\"approximate\",\"approximate_nonholonomic\"],\"t_end\":6," \
                    "\"samples\":3,\"torques\":{\"type\":\"sine\",\"amplitude\":[0.1,0.1,0.1,0.1],\"frequency\":" \
                    "[1000,1000,1000,1000]}},\"parameters\":[{\"path\":\"/initial/omega\",\"values\":" OMEGAS "}," \
                    "{\"path\":\"/initial/x\",\"values\":" XS "}]}"
#define LIGHT_SWEEP "{\"base\":" LIGHT ",\"parameters\":[{\"path\":\"/initial/omega\",\"values\":" OMEGAS \
                    "},{\"path\":\"/initial/x\",\"values\":" XS "}]}"
/* one point of the same ~3 s compare */
#define SLOW_SWEEP "{\"base\":" SLOW_BASE ",\"parameters\":[{\"path\":\"/initial/omega\",\"values\":[0]}]}"

typedef struct post {
    int port;
    const char *path, *body;
    long status;
    char body_head[200];
    double sent, answered;
    atomic_int done;
} post;

static void *post_thread(void *arg)
{
    post *p = arg;
    http_reply r;
    p->sent = http_mono_s();
    p->status = http_post_json(p->port, p->path, p->body, &r) == 0 ? r.status : -1;
    p->answered = http_mono_s();
    if (p->status > 0) {
        snprintf(p->body_head, sizeof p->body_head, "%s", r.body);
        http_reply_free(&r);
    }
    atomic_store(&p->done, 1);
    return NULL;
}

/* A raw compare POST whose client will hang up: the socket, or -1. */
static int raw_post_open(int port, const char *body)
{
    int fd = raw_connect(NULL, port);
    if (fd < 0)
        return -1;
    char req[1024];
    int n = snprintf(req, sizeof req,
                     "POST /api/v1/compare HTTP/1.1\r\nHost: x\r\nContent-Type: application/json\r\n"
                     "Content-Length: %zu\r\n\r\n%s", strlen(body), body);
    if (raw_send_all(fd, req, (size_t)n) != 0) {
        close(fd);
        return -1;
    }
    return fd;
}

static void test_sweep_deadline_from_arrival(void)
{
    test_server s;
    const char *args[] = {"--workers", "1", "--deadline", "3", "--quiet", NULL};
    CHECK(server_spawn(&s, binary, args) == 0);
    int blocker = raw_post_open(s.port, SLOW_BASE);
    CHECK(blocker >= 0);
    CHECK(http_metric_await_at_least(s.port, "mecanum_workers_busy", 1, 10) >= 1);
    post sw = {.port = s.port, .path = "/api/v1/sweep", .body = SLOW_SWEEP};
    pthread_t t;
    pthread_create(&t, NULL, post_thread, &sw);
    CHECK(http_metric_await_at_least(s.port, "mecanum_queue_waiting_requests", 1, 10) >= 1);
    /* the decode waits 1.5 s; then the blocker's client hangs up, freeing the worker */
    struct pollfd p = {.fd = blocker, .events = POLLIN};
    (void)poll(&p, 1, 1500);
    close(blocker);
    pthread_join(t, NULL);
    const double took = sw.answered - sw.sent;
    fprintf(stderr, "sync sweep behind a 1.5 s wait, --deadline 3: %ld after %.2f s: %s\n", sw.status, took, sw.body_head);
    CHECK(sw.status == 504 || sw.status == 503);
    CHECK(took < 3.0 + 0.9);
    CHECK(server_terminate(&s) == 0);
}

/* The job's status at loc (copied into st); the HTTP status. */
static long job_status(int port, const char *loc, char *st, size_t cap)
{
    http_reply r;
    if (http_request(port, "GET", loc, NULL, NULL, &r) != 0)
        return -1;
    cJSON *j = cJSON_Parse(r.body);
    const cJSON *s = cJSON_GetObjectItem(j, "status");
    snprintf(st, cap, "%s", cJSON_IsString(s) ? s->valuestring : "(none)");
    cJSON_Delete(j);
    const long code = r.status;
    http_reply_free(&r);
    return code;
}

static void test_job_deadline_from_arrival(void)
{
    test_server s;
    const char *args[] = {"--workers", "1", "--job-deadline", "3", "--quiet", NULL};
    CHECK(server_spawn(&s, binary, args) == 0);
    int blocker = raw_post_open(s.port, SLOW_BASE);
    CHECK(blocker >= 0);
    CHECK(http_metric_await_at_least(s.port, "mecanum_workers_busy", 1, 10) >= 1);
    int fd = raw_connect(NULL, s.port);
    char req[2048];
    int n = snprintf(req, sizeof req, "POST /api/v1/sweep HTTP/1.1\r\nHost: x\r\nContent-Type: application/json\r\n"
                     "Prefer: respond-async\r\nContent-Length: %zu\r\n\r\n%s", strlen(SLOW_SWEEP), SLOW_SWEEP);
    const double sent = http_mono_s();
    CHECK(fd >= 0 && raw_send_all(fd, req, (size_t)n) == 0);
    CHECK(http_metric_await_at_least(s.port, "mecanum_queue_waiting_requests", 1, 10) >= 1);
    /* the decode waits 1.5 s; then the blocker's client hangs up, freeing the worker */
    struct pollfd p = {.fd = blocker, .events = POLLIN};
    (void)poll(&p, 1, 1500);
    close(blocker);
    char reply[4096], loc[128] = "", st[32] = "";
    CHECK(raw_read_reply(fd, 30, reply, sizeof reply) == 202);
    close(fd);
    const char *l = strstr(reply, "\r\nLocation: ");
    if (l)
        sscanf(l + 12, "%127s", loc);
    double ended = 0;
    while (loc[0] && job_status(s.port, loc, st, sizeof st) == 200 && ended == 0) {
        if (strcmp(st, "queued") != 0 && strcmp(st, "running") != 0)
            ended = http_mono_s();
        struct pollfd none = {.fd = -1};
        (void)poll(&none, 0, 20); /* sampling interval */
    }
    fprintf(stderr, "async job behind a 1.5 s wait, --job-deadline 3: %s after %.2f s\n", st, ended - sent);
    CHECK(strcmp(st, "failed") == 0);
    CHECK(ended > 0 && ended - sent < 3.0 + 0.9);
    CHECK(server_terminate(&s) == 0);
}

static double queue_est_wait(int port)
{
    http_reply r;
    double v = -1;
    if (http_request(port, "GET", "/api/v1/queue", NULL, NULL, &r) == 0 && r.status == 200) {
        cJSON *j = cJSON_Parse(r.body);
        cJSON *e = cJSON_GetObjectItem(j, "est_wait_s");
        v = cJSON_IsNumber(e) ? e->valuedouble : -1;
        cJSON_Delete(j);
    }
    if (r.body)
        http_reply_free(&r);
    return v;
}

static void test_est_wait_counts_running(void)
{
    test_server s;
    const char *args[] = {"--workers", "1", "--quiet", NULL};
    CHECK(server_spawn(&s, binary, args) == 0);
    for (int i = 0; i < 5; i++) /* a drain rate to estimate with */
        expect_reply(s.port, "POST", "/api/v1/simulate", LIGHT, (const char *const[]){"Content-Type: application/json", NULL},
                     200, NULL);
    post slow = {.port = s.port, .path = "/api/v1/compare", .body = SLOW_BASE};
    pthread_t t;
    pthread_create(&t, NULL, post_thread, &slow);
    CHECK(http_metric_await_at_least(s.port, "mecanum_workers_busy", 1, 10) >= 1);
    const double first = http_mono_s();
    double max_est = 0, min_est = 1e9, last = -1;
    int readings = 0;
    while (!atomic_load(&slow.done)) {
        const double est = queue_est_wait(s.port);
        if (atomic_load(&slow.done))
            break; /* the worker may have been free when it was read */
        if (last >= 0) /* the last reading may come after the compare ended, before its reply */
            min_est = last < min_est ? last : min_est;
        last = est;
        readings++;
        max_est = est > max_est ? est : max_est;
        struct pollfd none = {.fd = -1};
        (void)poll(&none, 0, 50); /* sampling interval */
    }
    pthread_join(t, NULL);
    const double real = slow.answered - first;
    fprintf(stderr, "est_wait_s while a %.2f s compare held the only worker: %d readings, %.3g..%.3g s\n", real,
            readings, min_est, max_est);
    CHECK(slow.status == 200);
    CHECK(readings > 1 && min_est > 0);
    CHECK(max_est >= 0.25 * real && max_est <= 4 * real + 1);
    CHECK(server_terminate(&s) == 0);
}

static void test_sweep_estimate_is_its_own(void)
{
    test_server s;
    const char *args[] = {"--workers", "1", "--deadline", "10", "--quiet", NULL};
    CHECK(server_spawn(&s, binary, args) == 0);
    http_reply r;
    CHECK(http_post_json(s.port, "/api/v1/sweep", HEAVY_SWEEP, &r) == 0);
    char code[64];
    fprintf(stderr, "heavy sweep: %ld after %.2f s: %.160s\n", r.status, r.seconds, r.body ? r.body : "");
    CHECK(r.status == 503 && strcmp(http_error_code(&r, code, sizeof code), "busy") == 0);
    http_reply_free(&r);
    for (int i = 0; i < 3; i++) { /* the issue saw it three times over */
        CHECK(http_post_json(s.port, "/api/v1/sweep", LIGHT_SWEEP, &r) == 0);
        fprintf(stderr, "light sweep after it: %ld after %.2f s: %.120s\n", r.status, r.seconds, r.body ? r.body : "");
        CHECK(r.status == 200);
        http_reply_free(&r);
    }
    CHECK(server_terminate(&s) == 0);
}

int main(int argc, char **argv)
{
    if (argc < 2) {
        fprintf(stderr, "usage: test_estimates SERVER_BINARY\n");
        return 2;
    }
    binary = argv[1];
    curl_global_init(CURL_GLOBAL_ALL);
    test_sweep_deadline_from_arrival();
    test_job_deadline_from_arrival();
    test_est_wait_counts_running();
    test_sweep_estimate_is_its_own();
    curl_global_cleanup();
    return check_summary("test_estimates");
}
