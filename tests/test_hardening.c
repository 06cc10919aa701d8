/*
 * Hardening of mecanum-server, over real HTTP on loopback, bounded in time:
 *
 *  1. Bad-input battery: every case of validation_cases.tsv POSTed to the
 *     server (documented status and code), plus HTTP-level abuse (oversized
 *     bodies with and without Content-Length, a Content-Length that lies both
 *     ways, invalid UTF-8, NUL bytes, nesting deeper than cJSON allows, huge
 *     URLs and headers, unsupported methods).  After every case a valid
 *     request must succeed.
 *  2. Overload: many more concurrent clients than workers + queue for a few
 *     seconds: only 200 and 503 (with Retry-After), 503s answered at once,
 *     no transport errors or hangs, the server alive after; goodput and
 *     latency percentiles printed.
 *  3. Slow clients: hundreds of connections trickling headers a byte at a
 *     time from 127.0.0.2 (per-IP limit) while a normal client on 127.0.0.1
 *     is served; idle connections are closed after the connection timeout.
 *  4. Memory: maximum-size comparisons (3 models x max samples) keep the
 *     server's peak RSS under the stated worst case, and RSS flat across
 *     rounds.
 *
 * Usage: test_hardening SERVER_BINARY VALIDATION_CASES.tsv
 */
#include <arpa/inet.h>
#include <errno.h>
#include <fcntl.h>
#include <math.h>
#include <netinet/in.h>
#include <poll.h>
#include <pthread.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/socket.h>
#include <time.h>
#include <unistd.h>

#include <cjson/cJSON.h>
#include <curl/curl.h>

#include "check.h"
#include "http_client.h"
#include "http_expect.h"
#include "request.h"
#include "response.h"

static const char *binary;

/* Under ASan the server's RSS holds shadow memory and a quarantine of freed
 * blocks, so RSS checks are only made in the plain build (scripts/test.sh). */
#if defined(__SANITIZE_ADDRESS__)
#define UNDER_ASAN 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
#define UNDER_ASAN 1
#endif
#endif
#ifndef UNDER_ASAN
#define UNDER_ASAN 0
#endif
#define VALID "{\"t_end\":1,\"samples\":11,\"torques\":{\"type\":\"constant\",\"values\":[0.05,0.25,-0.05,0.2]}}"

static double now_s(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static int cases_tried;

static void still_serving(int port, const char *after)
{
    http_reply r;
    int ok = http_post_json(port, "/api/v1/simulate", VALID, &r) == 0 && r.status == 200;
    if (!ok)
        fprintf(stderr, "valid request failed after: %s\n", after);
    CHECK(ok);
    http_reply_free(&r);
}

static void expect(int port, const char *method, const char *path, const char *body,
                   const char *const *headers, long status, const char *code, const char *what)
{
    cases_tried++;
    if (!expect_reply(port, method, path, body, headers, status, code))
        fprintf(stderr, "  the case: %.300s\n", what);
    still_serving(port, what);
}

/* ---- raw sockets, for what libcurl will not send ---- */

static int connect_from(const char *src, int port)
{
    int fd = socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0);
    if (fd < 0)
        return -1;
    if (src) {
        struct sockaddr_in s = {.sin_family = AF_INET};
        inet_pton(AF_INET, src, &s.sin_addr);
        if (bind(fd, (struct sockaddr *)&s, sizeof s) != 0) {
            close(fd);
            return -1;
        }
    }
    struct sockaddr_in a = {.sin_family = AF_INET, .sin_port = htons((uint16_t)port)};
    inet_pton(AF_INET, "127.0.0.1", &a.sin_addr);
    if (connect(fd, (struct sockaddr *)&a, sizeof a) != 0) {
        close(fd);
        return -1;
    }
    return fd;
}

/* Sends raw bytes, reads until close or timeout; returns the status or 0. */
static int raw_exchange(int port, const char *data, size_t len, double timeout_s, char *reply, size_t cap)
{
    int fd = connect_from(NULL, port);
    if (fd < 0)
        return -1;
    size_t off = 0;
    while (off < len) {
        ssize_t w = send(fd, data + off, len - off, MSG_NOSIGNAL);
        if (w <= 0)
            break;
        off += (size_t)w;
    }
    size_t got = 0;
    double until = now_s() + timeout_s;
    while (got + 1 < cap && now_s() < until) {
        struct pollfd p = {.fd = fd, .events = POLLIN};
        if (poll(&p, 1, 100) <= 0)
            continue;
        ssize_t r = recv(fd, reply + got, cap - 1 - got, 0);
        if (r <= 0)
            break;
        got += (size_t)r;
    }
    reply[got] = '\0';
    close(fd);
    int status = 0;
    if (got > 12 && strncmp(reply, "HTTP/1.", 7) == 0)
        status = atoi(reply + 9);
    return status;
}

static void test_battery(int port, const char *cases_path)
{
    FILE *f = fopen(cases_path, "r");
    CHECK(f != NULL);
    char line[8192];
    int from_table = 0;
    while (f && fgets(line, sizeof line, f)) {
        if (line[0] == '#' || line[0] == '\n')
            continue;
        line[strcspn(line, "\n")] = '\0';
        char *kind = strtok(line, "\t"), *code = strtok(NULL, "\t"), *field = strtok(NULL, "\t");
        char *body = strtok(NULL, "");
        if (!kind || !code || !field)
            continue;
        static const char *const json[] = {"Content-Type: application/json", NULL};
        char path[64];
        snprintf(path, sizeof path, "/api/v1/%s", kind);
        long status = strcmp(code, "invalid_json") == 0 ? 400 : 422;
        expect(port, "POST", path, body ? body : "", json, status, code, body ? body : "(empty body)");
        from_table++;
    }
    if (f)
        fclose(f);
    CHECK(from_table >= 70);

    static const char *const json[] = {"Content-Type: application/json", NULL};
    static const char *const chunked[] = {"Content-Type: application/json", "Transfer-Encoding: chunked", NULL};
    char *big = malloc(2 << 20);
    memset(big, ' ', 2 << 20);
    big[(2 << 20) - 1] = '\0';
    expect(port, "POST", "/api/v1/simulate", big, json, 413, "body_too_large", "2 MiB with Content-Length");
    expect(port, "POST", "/api/v1/simulate", big, chunked, 413, "body_too_large", "2 MiB chunked");
    free(big);
    expect(port, "POST", "/api/v1/simulate", "{\"t_end\": 1, \"model\": \"\xff\xfe\"}", json, 400, "invalid_json", "invalid UTF-8");
    expect(port, "POST", "/api/v1/simulate", "{\"t_end\": 1, \"model\": \"\xc0\xaf\"}", json, 400, "invalid_json", "overlong UTF-8");
    expect(port, "POST", "/api/v1/simulate", "{\"t_end\": 1, \"model\": \"ex\\u0000act\", \"torques\": {\"type\": \"constant\", \"values\": [0,0,0,0]}}",
           json, 422, "unknown_model", "escaped NUL in a string");
    char *deep = malloc(20002);
    for (int i = 0; i < 10000; i++)
        deep[i] = '[', deep[10000 + i] = ']';
    deep[20000] = '\0';
    expect(port, "POST", "/api/v1/simulate", deep, json, 400, "invalid_json", "nesting 10000 deep");
    free(deep);
    expect(port, "POST", "/api/v1/simulate", "{\"t_end\": 1e999, \"torques\": {\"type\": \"constant\", \"values\": [0,0,0,0]}}", json,
           422, "invalid_value", "1e999");
    expect(port, "POST", "/api/v1/simulate", "{\"t_end\": -1e999, \"torques\": {\"type\": \"constant\", \"values\": [0,0,0,0]}}", json,
           422, "invalid_value", "-1e999");
    expect(port, "POST", "/api/v1/simulate", "{\"t_end\": NaN, \"torques\": {\"type\": \"constant\", \"values\": [0,0,0,0]}}", json,
           400, "invalid_json", "NaN literal");
    expect(port, "POST", "/api/v1/simulate", "{\"robot\": {\"rho\": 1e-300, \"l\": 1e-300}, \"t_end\": 1, \"torques\": {\"type\": \"constant\", \"values\": [0,0,0,0]}}",
           json, 422, "invalid_value", "rho + l tiny");
    const char *const methods[] = {"PATCH", "PUT", "DELETE", "TRACE", "OPTIONS"};
    for (size_t i = 0; i < sizeof methods / sizeof methods[0]; i++)
        expect(port, methods[i], "/api/v1/simulate", NULL, NULL, 405, "method_not_allowed", methods[i]);
    expect(port, "BREW", "/api/v1/models", NULL, NULL, 405, "method_not_allowed", "unknown method");

    /* what libcurl will not send: MHD's own answers (status only) */
    char reply[4096];
    char *url = malloc(200000);
    int n = snprintf(url, 200000, "GET /");
    memset(url + n, 'a', 150000);
    strcpy(url + n + 150000, " HTTP/1.1\r\nHost: x\r\n\r\n");
    int st = raw_exchange(port, url, strlen(url), 3, reply, sizeof reply);
    cases_tried++;
    CHECK(st == 414 || st == 431 || st == 413);
    n = snprintf(url, 200000, "GET /healthz HTTP/1.1\r\nHost: x\r\nX-Long: ");
    memset(url + n, 'b', 150000);
    strcpy(url + n + 150000, "\r\n\r\n");
    st = raw_exchange(port, url, strlen(url), 3, reply, sizeof reply);
    cases_tried++;
    CHECK(st == 431 || st == 413 || st == 414);
    free(url);
    still_serving(port, "huge URL and header");
    /* Content-Length shorter than the body: the declared part is judged */
    const char *shorter = "POST /api/v1/simulate HTTP/1.1\r\nHost: x\r\nContent-Type: application/json\r\n"
                          "Content-Length: 10\r\nConnection: close\r\n\r\n" VALID;
    st = raw_exchange(port, shorter, strlen(shorter), 3, reply, sizeof reply);
    cases_tried++;
    CHECK(st == 400 && strstr(reply, "\"invalid_json\""));
    /* Content-Length longer than the body: the server waits, then drops the
     * connection at the connection timeout (2 s here) without answering */
    const char *longer = "POST /api/v1/simulate HTTP/1.1\r\nHost: x\r\nContent-Type: application/json\r\n"
                         "Content-Length: 5000\r\n\r\n{\"t_end\": 1";
    double t0 = now_s();
    st = raw_exchange(port, longer, strlen(longer), 10, reply, sizeof reply);
    double waited = now_s() - t0;
    cases_tried++;
    CHECK(st == 0 && waited > 1.5 && waited < 9.5); /* dropped by the timeout */
    /* Content-Length that is not a number, or absurd */
    const char *junk = "POST /api/v1/simulate HTTP/1.1\r\nHost: x\r\nContent-Length: 99999999999999999999\r\n\r\n";
    st = raw_exchange(port, junk, strlen(junk), 3, reply, sizeof reply);
    cases_tried++;
    CHECK(st >= 400 && st < 500);
    still_serving(port, "lying Content-Length");
    printf("# battery: %d cases, each followed by a valid request that succeeded\n", cases_tried);
    CHECK(cases_tried >= 40);
}

/* ---- overload ---- */

/* Sweeps and jobs: every bad input gets its 4xx and the server keeps serving. */
static void test_sweep_battery(int port)
{
    const char *const json[] = {"Content-Type: application/json", NULL};
    const char *const async[] = {"Content-Type: application/json", "Prefer: respond-async", NULL};
#define SB "{\"base\":{\"torques\":{\"type\":\"constant\",\"values\":[0,0,0,0]},\"t_end\":1,\"samples\":11},"
    static const struct { const char *body; long status; const char *code; } cases[] = {
        {"", 400, "invalid_json"},
        {"[]", 422, "invalid_type"},
        {"{\"base\":1,\"parameters\":[{\"path\":\"/t_end\",\"values\":[1]}]}", 422, "invalid_type"},
        {SB "\"parameters\":{}}", 422, "invalid_value"},
        {SB "\"parameters\":[1]}", 422, "invalid_type"},
        {SB "\"parameters\":[{\"path\":\"\",\"values\":[1]}]}", 422, "invalid_value"},
        {SB "\"parameters\":[{\"path\":\"/\",\"values\":[1]}]}", 422, "unknown_field"}, /* the member "" */
        {SB "\"parameters\":[{\"path\":\"/torques/values/~2\",\"values\":[1]}]}", 422, "invalid_value"},
        {SB "\"parameters\":[{\"path\":\"/torques/values/-\",\"values\":[1]}]}", 422, "invalid_value"},
        {SB "\"parameters\":[{\"path\":\"/torques/values/99999999999999999999\",\"values\":[1]}]}", 422, "invalid_value"},
        {SB "\"parameters\":[{\"path\":\"/torques/values/01\",\"values\":[1]}]}", 422, "invalid_value"},
        {SB "\"parameters\":[{\"path\":\"/torques/type\",\"values\":[1]}]}", 422, "invalid_value"},
        {SB "\"parameters\":[{\"path\":\"/a/b/c/d/e\",\"values\":[1]}]}", 422, "unknown_field"},
        {SB "\"parameters\":[{\"path\":\"/t_end\",\"values\":[]}]}", 422, "invalid_value"},
        {SB "\"parameters\":[{\"path\":\"/t_end\",\"values\":[1e999]}]}", 422, "invalid_value"},
        {SB "\"parameters\":[{\"path\":\"/t_end\",\"values\":[\"1\"]}]}", 422, "invalid_value"},
        {SB "\"parameters\":[{\"path\":\"/t_end\",\"from\":1,\"to\":2,\"steps\":1e9}]}", 422, "invalid_value"},
        {SB "\"parameters\":[{\"path\":\"/t_end\",\"from\":1,\"to\":2,\"steps\":2.5}]}", 422, "invalid_value"},
        {SB "\"parameters\":[{\"path\":\"/t_end\",\"from\":1,\"to\":-1e999,\"steps\":3}]}", 422, "invalid_value"},
        {SB "\"parameters\":[{\"path\":\"/t_end\",\"values\":[1],\"steps\":3}]}", 422, "invalid_value"},
        {SB "\"parameters\":[{\"path\":\"/t_end\",\"values\":[1],\"extra\":3}]}", 422, "unknown_field"},
        {SB "\"parameters\":[{\"path\":\"/t_end\",\"values\":[1]},{\"path\":\"/samples\",\"values\":[2]},"
            "{\"path\":\"/robot/m0\",\"values\":[2]}]}", 422, "invalid_value"},
        {SB "\"parameters\":[{\"path\":\"/t_end\",\"from\":1,\"to\":2,\"steps\":1000},"
            "{\"path\":\"/samples\",\"from\":2,\"to\":1000,\"steps\":999}]}", 422, "limit_exceeded"},
        {SB "\"parameters\":[{\"path\":\"/t_end\",\"values\":[4000]}]}", 422, "limit_exceeded"},
        {SB "\"parameters\":[{\"path\":\"/t_end\",\"values\":[1]}],\"metric\":7}", 422, "invalid_value"},
        {SB "\"parameters\":[{\"path\":\"/t_end\",\"values\":[1]}],\"grid\":[]}", 422, "unknown_field"},
    };
#undef SB
    for (size_t i = 0; i < sizeof cases / sizeof cases[0]; i++)
        expect(port, "POST", "/api/v1/sweep", cases[i].body, i % 2 ? async : json, cases[i].status,
               cases[i].code, cases[i].body[0] ? cases[i].body : "(empty sweep)");
    /* job URLs that do not name a job */
    static const char *const urls[] = {
        "/api/v1/jobs/", "/api/v1/jobs/x", "/api/v1/jobs/0123456789ABCDEF0123456789ABCDEF",
        "/api/v1/jobs/0123456789abcdef0123456789abcdef0", "/api/v1/jobs/0123456789abcdef0123456789abcdef/",
        "/api/v1/jobs/0123456789abcdef0123456789abcdef/result/x", "/api/v1/jobs/../../etc/passwd",
        "/api/v1/jobs/%2e%2e/result", "/api/v1/jobs/0123456789abcdef0123456789abcdef",
    };
    for (size_t i = 0; i < sizeof urls / sizeof urls[0]; i++) {
        expect(port, "GET", urls[i], NULL, NULL, 404, "not_found", urls[i]);
        expect(port, "DELETE", urls[i], NULL, NULL, 404, "not_found", urls[i]);
    }
    expect(port, "PUT", "/api/v1/jobs/0123456789abcdef0123456789abcdef", "{}", json, 405, "method_not_allowed", "PUT job");
    expect(port, "POST", "/api/v1/jobs/0123456789abcdef0123456789abcdef/result", "{}", json, 405,
           "method_not_allowed", "POST result");
}

typedef struct load {
    int port;
    double until;
    long ok, busy, other, transport, busy_without_retry_after;
    double lat_ok[4000], lat_busy[40000];
    long n_ok, n_busy;
} load;

static void *load_client(void *arg)
{
    load *l = arg;
    const char *body = "{\"models\":[\"exact\",\"approximate\"],\"torques\":{\"type\":\"constant\",\"values\":[0.05,0.25,-0.05,0.2]},\"t_end\":6,\"samples\":201}";
    while (now_s() < l->until) {
        http_reply r;
        if (http_post_json(l->port, "/api/v1/compare", body, &r) != 0) {
            l->transport++;
            http_reply_free(&r);
            continue;
        }
        char ra[16];
        if (r.status == 200) {
            l->ok++;
            if (l->n_ok < 4000)
                l->lat_ok[l->n_ok++] = r.seconds;
        } else if (r.status == 503) {
            l->busy++;
            if (http_header(&r, "Retry-After", ra, sizeof ra) != 0)
                l->busy_without_retry_after++;
            if (l->n_busy < 40000)
                l->lat_busy[l->n_busy++] = r.seconds;
            usleep(2000); /* a client that retries at once is still a client */
        } else {
            l->other++;
        }
        http_reply_free(&r);
    }
    return NULL;
}

static int cmp_double(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return x < y ? -1 : x > y;
}

static double pct(double *v, long n, double p)
{
    if (n == 0)
        return NAN;
    qsort(v, (size_t)n, sizeof *v, cmp_double);
    long i = (long)ceil(p / 100.0 * (double)n) - 1;
    return v[i < 0 ? 0 : (i >= n ? n - 1 : i)];
}

static long rss_kb(pid_t pid, const char *key)
{
    char path[64], line[256];
    snprintf(path, sizeof path, "/proc/%d/status", (int)pid);
    FILE *f = fopen(path, "r");
    long v = -1;
    while (f && fgets(line, sizeof line, f))
        if (strncmp(line, key, strlen(key)) == 0)
            v = atol(line + strlen(key) + 1);
    if (f)
        fclose(f);
    return v;
}

static void test_overload(void)
{
    test_server s;
    const char *args[] = {"--workers", "2", "--queue", "6", "--quiet", NULL};
    CHECK(server_spawn(&s, binary, args) == 0);
    enum { CLIENTS = 32 };
    static load l[CLIENTS];
    pthread_t th[CLIENTS];
    long rss0 = rss_kb(s.pid, "VmRSS");
    double start = now_s();
    for (int i = 0; i < CLIENTS; i++) {
        memset(&l[i], 0, sizeof l[i]);
        l[i].port = s.port;
        l[i].until = start + 4.0;
        pthread_create(&th[i], NULL, load_client, &l[i]);
    }
    long ok = 0, busy = 0, other = 0, transport = 0, no_ra = 0;
    static double all_ok[CLIENTS * 4000], all_busy[CLIENTS * 40000];
    long nok = 0, nbusy = 0;
    for (int i = 0; i < CLIENTS; i++) {
        pthread_join(th[i], NULL);
        ok += l[i].ok, busy += l[i].busy, other += l[i].other, transport += l[i].transport;
        no_ra += l[i].busy_without_retry_after;
        memcpy(all_ok + nok, l[i].lat_ok, (size_t)l[i].n_ok * sizeof(double));
        nok += l[i].n_ok;
        memcpy(all_busy + nbusy, l[i].lat_busy, (size_t)l[i].n_busy * sizeof(double));
        nbusy += l[i].n_busy;
    }
    double secs = now_s() - start;
    long rss1 = rss_kb(s.pid, "VmRSS");
    printf("# overload: %d clients for %.1f s against 2 workers + 6 queue places: %ld ok (goodput %.1f/s), "
           "%ld refused 503, %ld other, %ld transport errors\n",
           CLIENTS, secs, ok, (double)ok / secs, busy, other, transport);
    printf("# overload latency, 200: p50 %.1f ms, p90 %.1f ms, p99 %.1f ms; 503: p50 %.2f ms, p99 %.2f ms\n",
           1e3 * pct(all_ok, nok, 50), 1e3 * pct(all_ok, nok, 90), 1e3 * pct(all_ok, nok, 99),
           1e3 * pct(all_busy, nbusy, 50), 1e3 * pct(all_busy, nbusy, 99));
    printf("# overload memory: RSS %ld kB before, %ld kB after\n", rss0, rss1);
    CHECK(ok > 0 && busy > 0);
    CHECK(other == 0 && transport == 0 && no_ra == 0);
    /* refused at once, not queued: refusals are far quicker than answers */
    CHECK(pct(all_busy, nbusy, 50) < 0.5 * pct(all_ok, nok, 50));
    if (!UNDER_ASAN)
        CHECK(rss1 < rss0 + 64 * 1024); /* no growth with thousands of requests */
    http_reply r;
    CHECK(http_post_json(s.port, "/api/v1/simulate", VALID, &r) == 0 && r.status == 200);
    http_reply_free(&r);
    CHECK(server_terminate(&s) == 0);
}

/* ---- slow clients ---- */

static void test_slowloris(void)
{
    test_server s;
    const char *args[] = {"--connection-timeout", "2", "--per-ip-limit", "64", "--max-connections", "400",
                          "--quiet", NULL};
    CHECK(server_spawn(&s, binary, args) == 0);
    enum { SLOW = 300 };
    int fds[SLOW], opened = 0;
    for (int i = 0; i < SLOW; i++) {
        fds[i] = connect_from("127.0.0.2", s.port);
        opened += fds[i] >= 0;
    }
    const char *req = "GET /healthz HTTP/1.1\r\nHost: x\r\nX-Slow: ";
    size_t pos = 0;
    double worst = 0, start = now_s();
    int served = 0;
    while (now_s() - start < 3.0) { /* one byte per connection every 50 ms */
        for (int i = 0; i < SLOW; i++)
            if (fds[i] >= 0 && send(fds[i], req + pos % strlen(req), 1, MSG_NOSIGNAL) != 1) {
                close(fds[i]);
                fds[i] = -1;
            }
        pos++;
        http_reply r;
        if (http_request(s.port, "GET", "/healthz", NULL, NULL, &r) == 0 && r.status == 200) {
            served++;
            worst = fmax(worst, r.seconds);
        }
        http_reply_free(&r);
        usleep(50000);
    }
    int alive = 0;
    for (int i = 0; i < SLOW; i++)
        alive += fds[i] >= 0;
    printf("# slowloris: %d slow connections from 127.0.0.2 opened, %d still open after 3 s (per-IP limit 64); "
           "normal client served %d times, slowest %.1f ms\n",
           opened, alive, served, worst * 1e3);
    CHECK(served >= 30);  /* the normal client kept being served ... */
    CHECK(worst < 5.0);   /* ... and never stalled (a hang detector) */
    CHECK(alive <= 64 + 8); /* the per-IP limit held (a few may be mid-close) */
    for (int i = 0; i < SLOW; i++)
        if (fds[i] >= 0)
            close(fds[i]);
    /* idle connections are dropped after the connection timeout */
    int idle = connect_from(NULL, s.port);
    char buf[16];
    double t0 = now_s();
    struct pollfd p = {.fd = idle, .events = POLLIN};
    int closed = 0;
    while (now_s() - t0 < 10 && !closed)
        if (poll(&p, 1, 200) > 0)
            closed = recv(idle, buf, sizeof buf, 0) <= 0;
    double waited = now_s() - t0;
    printf("# idle connection closed by the server after %.1f s (timeout 2 s)\n", waited);
    CHECK(closed && waited > 1.5 && waited < 9.5); /* by the timeout, not before */
    close(idle);
    CHECK(server_terminate(&s) == 0);
}

/* ---- memory ---- */

typedef struct big {
    int port;
    long status;
    int curl_code;
} big;

static const char *BIG_BODY;

static void *big_post(void *arg)
{
    big *b = arg;
    http_reply r;
    if (http_post_json(b->port, "/api/v1/compare", BIG_BODY, &r) == 0)
        b->status = r.status;
    b->curl_code = r.curl_code;
    http_reply_free(&r);
    return NULL;
}

static void test_memory_bound(void)
{
    /* the default max_samples; under ASan (10x slower, RSS unmeasurable)
     * a smaller size still exercises every path for leaks */
    const size_t N = UNDER_ASAN ? 20000 : 100000;
    const unsigned workers = 2, queue = 6;
    static char body[512];
    snprintf(body, sizeof body,
             "{\"models\":[\"exact\",\"approximate\",\"approximate_nonholonomic\"],\"torques\":{\"type\":\"constant\","
             "\"values\":[0.05,0.25,-0.05,0.2]},\"t_end\":2,\"samples\":%zu}", N);
    BIG_BODY = body;
    /* the stated worst case per request, from the same formulas the server uses */
    api_request req;
    api_limits lim;
    api_limits_default(&lim);
    api_error err;
    CHECK(api_request_decode(body, strlen(body), API_COMPARE, &lim, &req, &err) == 0);
    size_t results = 0, states = 0;
    for (int i = 0; i < req.model_count; i++) {
        results += sim_result_bytes(req.models[i], N);
        states += (size_t)dyn_state_size(req.models[i]) * N * sizeof(double);
    }
    size_t response = api_response_bound(&req);
    api_request_free(&req);
    /* Every comparison with a job queued or running may hold the results of
     * its finished models: at most workers + queue of them.  At most
     * `workers` solve (states) or encode (response) at once. */
    size_t worst = (workers + queue) * results + workers * (states + response);
    printf("# memory: per max request: results %.1f MB, solver states %.1f MB, response bound %.1f MB; "
           "server worst case %.0f MB\n", results / 1e6, states / 1e6, response / 1e6, worst / 1e6);

    test_server s;
    const char *args[] = {"--workers", "2", "--queue", "6", "--quiet", NULL};
    CHECK(server_spawn(&s, binary, args) == 0);
    long base = rss_kb(s.pid, "VmRSS");
    long after_round[3] = {0};
    for (int round = 0; round < 3; round++) {
        enum { PAR = 4 };
        big b[PAR];
        pthread_t th[PAR];
        for (int i = 0; i < PAR; i++) {
            b[i] = (big){.port = s.port};
            pthread_create(&th[i], NULL, big_post, &b[i]);
        }
        int ok = 0;
        for (int i = 0; i < PAR; i++) {
            pthread_join(th[i], NULL);
            ok += b[i].status == 200 || b[i].status == 503;
            if (b[i].status != 200 && b[i].status != 503)
                fprintf(stderr, "max-size compare answered %ld (curl error %d: %s)\n", b[i].status,
                        b[i].curl_code, curl_easy_strerror((CURLcode)b[i].curl_code));
        }
        CHECK(ok == PAR);
        /* the client has the last byte before the server's completion
         * callback frees that response: settle for up to a second */
        after_round[round] = rss_kb(s.pid, "VmRSS");
        for (int i = 0; i < 10; i++) {
            usleep(100000);
            long v = rss_kb(s.pid, "VmRSS");
            after_round[round] = v < after_round[round] ? v : after_round[round];
        }
    }
    long peak = rss_kb(s.pid, "VmHWM");
    printf("# memory: RSS base %ld kB, peak %ld kB (%.0f MB above base, bound %.0f MB), after rounds %ld/%ld/%ld kB\n",
           base, peak, (peak - base) / 1024.0, worst / 1e6, after_round[0], after_round[1], after_round[2]);
    if (UNDER_ASAN) {
        printf("# memory: RSS checks skipped under ASan (shadow memory and quarantine)\n");
    } else {
        CHECK((double)(peak - base) * 1024.0 <= (double)worst);
        CHECK(after_round[2] <= after_round[0] + 32 * 1024); /* flat across rounds */
    }
    CHECK(server_terminate(&s) == 0);
}

int main(int argc, char **argv)
{
    if (argc < 3) {
        fprintf(stderr, "usage: test_hardening SERVER_BINARY VALIDATION_CASES\n");
        return 2;
    }
    binary = argv[1];
    curl_global_init(CURL_GLOBAL_ALL);
    test_server s;
    const char *args[] = {"--connection-timeout", "2", "--quiet", NULL};
    CHECK(server_spawn(&s, binary, args) == 0);
    test_battery(s.port, argv[2]);
    test_sweep_battery(s.port);
    CHECK(server_terminate(&s) == 0);
    test_overload();
    test_slowloris();
    test_memory_bound();
    curl_global_cleanup();
    return check_summary("test_hardening");
}
