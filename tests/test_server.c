/*
 * Integration tests of mecanum-server over real HTTP on loopback: every
 * endpoint, CSV, every error status, static files and traversal attempts,
 * the presets and OpenAPI examples really running, 50 concurrent compares
 * answered with the same numbers as the in-process handler, a full queue
 * answering 503 + Retry-After and then recovering, and a graceful stop with
 * requests in flight.
 *
 * Usage: test_server SERVER_BINARY
 */
#include <cjson/cJSON.h>
#include <curl/curl.h>
#include <pthread.h>
#include <stdatomic.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include "catalog.h"
#include "check.h"
#include "handler.h"
#include "http_client.h"
#include "http_expect.h"

static const char *binary;
static char static_dir[64];

#define FIG4 "{\"models\":[\"exact\",\"approximate\",\"approximate_nonholonomic\"],\"torques\":{\"type\":\"constant\",\"values\":[0.05,0.25,-0.05,0.2]},\"t_end\":2,\"samples\":201}"
/* about 1 s of solver work per model: a 1 kHz sine caps the step at 50 us */
#define SLOW_FIELDS "\"t_end\":20,\"samples\":3,\"torques\":{\"type\":\"sine\",\"amplitude\":[0.1,0.1,0.1,0.1],\"frequency\":[1000,1000,1000,1000]}"
#define SLOW "{" SLOW_FIELDS "}"
/* about 20 s of solver work: only for the deadline test */
#define VERY_SLOW "{\"t_end\":400,\"samples\":3,\"torques\":{\"type\":\"sine\",\"amplitude\":[0.1,0.1,0.1,0.1],\"frequency\":[1000,1000,1000,1000]}}"
#define SLOW_COMPARE "{\"models\":[\"exact\",\"approximate\"]," SLOW_FIELDS "}"

static void make_static_dir(void)
{
    snprintf(static_dir, sizeof static_dir, "/tmp/mecanum-static-%d", (int)getpid());
    char cmd[1024];
    snprintf(cmd, sizeof cmd,
             "rm -rf %s && mkdir -p %s/js && echo '<!doctype html><p>page' > %s/index.html && "
             "echo 'let a = 1;' > %s/js/app.js && ln -s /etc/passwd %s/leak.txt",
             static_dir, static_dir, static_dir, static_dir, static_dir);
    CHECK(system(cmd) == 0);
}

static cJSON *parse(const http_reply *r)
{
    return cJSON_ParseWithLength(r->body, r->len);
}

static void test_endpoints(int port)
{
    http_reply r;
    CHECK(http_request(port, "GET", "/healthz", NULL, NULL, &r) == 0 && r.status == 200);
    char v[256];
    CHECK(http_header(&r, "X-Served-By", v, sizeof v) == 0 && strcmp(v, "test-replica") == 0);
    http_reply_free(&r);
    CHECK(http_request(port, "GET", "/readyz", NULL, NULL, &r) == 0 && r.status == 200);
    http_reply_free(&r);

    CHECK(http_request(port, "GET", "/api/v1/models", NULL, NULL, &r) == 0 && r.status == 200);
    cJSON *j = parse(&r);
    cJSON *models = cJSON_GetObjectItem(j, "models");
    CHECK(cJSON_GetArraySize(models) == 3);
    CHECK(strstr(r.body, "\"equations\":\"(64)-(67)") != NULL);
    cJSON_Delete(j);
    http_reply_free(&r);

    /* presets: each request runs through /compare */
    CHECK(http_request(port, "GET", "/api/v1/presets", NULL, NULL, &r) == 0 && r.status == 200);
    j = parse(&r);
    cJSON *presets = cJSON_GetObjectItem(j, "presets");
    CHECK(cJSON_GetArraySize(presets) == (int)api_preset_count);
    int figures = 0;
    cJSON *p;
    cJSON_ArrayForEach(p, presets)
    {
        const char *id = cJSON_GetObjectItem(p, "id")->valuestring;
        figures += strncmp(id, "figure", 6) == 0;
        char *req = cJSON_PrintUnformatted(cJSON_GetObjectItem(p, "request"));
        http_reply c;
        CHECK(http_post_json(port, "/api/v1/compare", req, &c) == 0);
        if (c.status != 200)
            fprintf(stderr, "preset %s: %ld %.200s\n", id, c.status, c.body);
        CHECK(c.status == 200);
        http_reply_free(&c);
        free(req);
    }
    CHECK(figures == 3);
    cJSON_Delete(j);
    http_reply_free(&r);

    /* the limits the page reads, as configured */
    CHECK(http_request(port, "GET", "/api/v1/limits", NULL, NULL, &r) == 0 && r.status == 200);
    j = parse(&r);
    CHECK(cJSON_GetObjectItem(j, "sweep_sync_points") && cJSON_GetObjectItem(j, "sweep_sync_points")->valuedouble == 256);
    CHECK(cJSON_GetObjectItem(j, "workers") && cJSON_GetObjectItem(j, "workers")->valuedouble == 2);
    CHECK(cJSON_GetObjectItem(j, "max_samples") && cJSON_GetObjectItem(j, "max_samples")->valuedouble == 100000);
    cJSON_Delete(j);
    http_reply_free(&r);

    /* OpenAPI: valid JSON, 3.1, and every request example really runs */
    CHECK(http_request(port, "GET", "/api/v1/openapi.json", NULL, NULL, &r) == 0 && r.status == 200);
    j = parse(&r);
    CHECK(j != NULL);
    CHECK(strcmp(cJSON_GetObjectItem(j, "openapi")->valuestring, "3.1.0") == 0);
    int examples = 0;
    const char *const paths[] = {"/api/v1/simulate", "/api/v1/compare", "/api/v1/sweep"};
    for (int i = 0; i < 3; i++) {
        cJSON *ex = cJSON_GetObjectItem(
            cJSON_GetObjectItem(
                cJSON_GetObjectItem(cJSON_GetObjectItem(cJSON_GetObjectItem(
                                                            cJSON_GetObjectItem(cJSON_GetObjectItem(j, "paths"), paths[i]),
                                                            "post"),
                                                        "requestBody"),
                                    "content"),
                "application/json"),
            "examples");
        cJSON *e;
        cJSON_ArrayForEach(e, ex)
        {
            char *body = cJSON_PrintUnformatted(cJSON_GetObjectItem(e, "value"));
            http_reply c;
            CHECK(http_post_json(port, paths[i], body, &c) == 0 && c.status == 200);
            examples++;
            http_reply_free(&c);
            free(body);
        }
    }
    CHECK(examples == 6);
    cJSON_Delete(j);
    http_reply_free(&r);

    CHECK(http_request(port, "GET", "/metrics", NULL, NULL, &r) == 0 && r.status == 200);
    CHECK(strstr(r.body, "mecanum_http_requests_total{endpoint=\"compare\",status=\"200\"}") != NULL);
    CHECK(strstr(r.body, "mecanum_simulation_seconds_bucket{le=\"+Inf\"}") != NULL);
    CHECK(strstr(r.body, "mecanum_queue_depth 0") != NULL);
    http_reply_free(&r);
}

/* The server's numbers are the in-process handler's numbers. */
static void test_simulate_matches_handler(int port)
{
    const char *req = "{\"model\":\"approximate\",\"torques\":{\"type\":\"constant\",\"values\":[0.05,0.25,-0.05,0.2]},\"t_end\":3,\"samples\":31}";
    http_reply r;
    CHECK(http_post_json(port, "/api/v1/simulate", req, &r) == 0 && r.status == 200);
    api_limits lim;
    api_limits_default(&lim);
    api_response local;
    CHECK(api_handle(API_SIMULATE, req, strlen(req), &lim, API_JSON, &local) == 0);
    /* identical up to the stats block (wall time differs) */
    const char *a = strstr(r.body, "\"stats\""), *b = strstr(local.body, "\"stats\"");
    CHECK(a && b && (a - r.body) == (b - local.body) && memcmp(r.body, local.body, (size_t)(a - r.body)) == 0);
    api_response_free(&local);
    http_reply_free(&r);

    /* CSV by query and by Accept */
    CHECK(http_post_json(port, "/api/v1/simulate?format=csv", req, &r) == 0 && r.status == 200);
    CHECK(strncmp(r.body, "t,x,y,psi,", 10) == 0);
    int rows = 0;
    for (const char *c = r.body; *c; c++)
        rows += *c == '\n';
    CHECK(rows == 32);
    char ct[128];
    CHECK(http_header(&r, "Content-Type", ct, sizeof ct) == 0 && strncmp(ct, "text/csv", 8) == 0);
    http_reply_free(&r);
    static const char *const accept[] = {"Content-Type: application/json", "Accept: text/csv", NULL};
    CHECK(http_request(port, "POST", "/api/v1/compare", FIG4, accept, &r) == 0 && r.status == 200);
    CHECK(strncmp(r.body, "model,t,x,", 10) == 0);
    http_reply_free(&r);
}

static void test_errors(int port)
{
    static const char *const json[] = {"Content-Type: application/json", NULL};
    static const char *const form[] = {"Content-Type: application/x-www-form-urlencoded", NULL};
    expect_reply(port, "POST", "/api/v1/simulate", "{\"t_end\": 1,", json, 400, "invalid_json");
    expect_reply(port, "POST", "/api/v1/simulate", "", json, 400, "invalid_json");
    expect_reply(port, "GET", "/api/v1/nothing", NULL, NULL, 404, "not_found");
    expect_reply(port, "GET", "/api/v1/simulate", NULL, NULL, 405, "method_not_allowed");
    expect_reply(port, "DELETE", "/api/v1/models", NULL, NULL, 405, "method_not_allowed");
    expect_reply(port, "POST", "/api/v1/simulate", "{}", form, 415, "unsupported_media_type");
    expect_reply(port, "POST", "/api/v1/simulate",
                 "{\"robot\":{\"m0\":-1},\"t_end\":1,\"torques\":{\"type\":\"constant\",\"values\":[0,0,0,0]}}",
                 json, 422, "invalid_value");
    expect_reply(port, "POST", "/api/v1/simulate",
                 "{\"t_end\":1e999,\"torques\":{\"type\":\"constant\",\"values\":[0,0,0,0]}}", json, 422,
                 "invalid_value");
    expect_reply(port, "POST", "/api/v1/compare",
                 "{\"models\":[\"exact\",\"magic\"],\"t_end\":1,\"torques\":{\"type\":\"constant\",\"values\":[0,0,0,0]}}",
                 json, 422, "unknown_model");
    expect_reply(port, "POST", "/api/v1/simulate",
                 "{\"t_end\":1,\"samples\":100001,\"torques\":{\"type\":\"constant\",\"values\":[0,0,0,0]}}",
                 json, 422, "limit_exceeded");
    expect_reply(port, "POST", "/api/v1/simulate",
                 "{\"t_end\":1,\"torques\":{\"type\":\"piecewise_constant\",\"t\":[0,0],\"values\":[[0,0,0,0],[0,0,0,0]]}}",
                 json, 422, "invalid_value");
    expect_reply(port, "POST", "/api/v1/simulate",
                 "{\"t_end\":10,\"solver\":{\"max_steps\":10},\"torques\":{\"type\":\"constant\",\"values\":[0.05,0.25,-0.05,0.2]}}",
                 json, 422, "step_limit");
    /* the 405 names what is allowed */
    http_reply r;
    char allow[64];
    CHECK(http_request(port, "PUT", "/api/v1/compare", "{}", json, &r) == 0 && r.status == 405);
    CHECK(http_header(&r, "Allow", allow, sizeof allow) == 0 && strcmp(allow, "POST") == 0);
    http_reply_free(&r);
    /* 413: declared too large, and streamed (chunked) past the limit */
    char *big = malloc(3 << 20);
    memset(big, ' ', 3 << 20);
    big[(3 << 20) - 1] = '\0';
    expect_reply(port, "POST", "/api/v1/simulate", big, json, 413, "body_too_large");
    static const char *const chunked[] = {"Content-Type: application/json", "Transfer-Encoding: chunked", NULL};
    expect_reply(port, "POST", "/api/v1/simulate", big, chunked, 413, "body_too_large");
    free(big);
    /* and the server still serves */
    CHECK(http_request(port, "GET", "/healthz", NULL, NULL, &r) == 0 && r.status == 200);
    http_reply_free(&r);
}

static void test_static(int port)
{
    http_reply r;
    char v[128];
    CHECK(http_request(port, "GET", "/", NULL, NULL, &r) == 0 && r.status == 200);
    CHECK(strstr(r.body, "<p>page") != NULL);
    CHECK(http_header(&r, "Content-Type", v, sizeof v) == 0 && strncmp(v, "text/html", 9) == 0);
    CHECK(http_header(&r, "Cache-Control", v, sizeof v) == 0 && strcmp(v, "no-cache") == 0);
    CHECK(http_header(&r, "Last-Modified", v, sizeof v) == 0);
    http_reply_free(&r);
    CHECK(http_request(port, "GET", "/js/app.js", NULL, NULL, &r) == 0 && r.status == 200);
    CHECK(http_header(&r, "Content-Type", v, sizeof v) == 0 && strncmp(v, "text/javascript", 15) == 0);
    http_reply_free(&r);
    CHECK(http_request(port, "HEAD", "/js/app.js", NULL, NULL, &r) == 0 && r.status == 200 && r.len == 0);
    http_reply_free(&r);
    const char *const attempts[] = {"/missing.html", "/../../../../etc/passwd", "/%2e%2e/%2e%2e/etc/passwd",
                                    "/js/%2E%2E/%2E%2E/etc/passwd", "/leak.txt", "/js/..%2f..%2fetc/passwd",
                                    "/./index.html", "/js"};
    for (size_t i = 0; i < sizeof attempts / sizeof attempts[0]; i++) {
        CHECK(http_request(port, "GET", attempts[i], NULL, NULL, &r) == 0);
        if (r.status != 404 || strstr(r.body, "root:"))
            fprintf(stderr, "static %s: %ld\n", attempts[i], r.status);
        CHECK(r.status == 404 && strstr(r.body, "root:") == NULL);
        http_reply_free(&r);
    }
    expect_reply(port, "POST", "/index.html", "x", NULL, 405, "method_not_allowed");
}

typedef struct conc {
    int port;
    const char *body;
    long status;
    char *reply;
    atomic_int finished;
} conc;

static void *concurrent_post(void *arg)
{
    conc *c = arg;
    http_reply r;
    if (http_post_json(c->port, "/api/v1/compare", c->body, &r) == 0) {
        c->status = r.status;
        c->reply = r.body;
    }
    atomic_store(&c->finished, 1);
    return NULL;
}

/* Starts n threads, each POSTing `body` to /api/v1/compare once. */
static void start_posts(conc *c, pthread_t *th, int n, int port, const char *body)
{
    for (int i = 0; i < n; i++) {
        c[i] = (conc){.port = port, .body = body};
        pthread_create(&th[i], NULL, concurrent_post, &c[i]);
    }
}

static void test_concurrent(void)
{
    test_server s;
    const char *args[] = {"--workers", "2", "--queue", "200", "--quiet", "--static", static_dir, NULL};
    CHECK(server_spawn(&s, binary, args) == 0);
    api_limits lim;
    api_limits_default(&lim);
    api_response local;
    CHECK(api_handle(API_COMPARE, FIG4, strlen(FIG4), &lim, API_JSON, &local) == 0);
    const char *cut = strstr(local.body, "\"stats\"");
    enum { N = 50 };
    conc c[N];
    pthread_t th[N];
    start_posts(c, th, N, s.port, FIG4);
    int same = 0, ok = 0;
    for (int i = 0; i < N; i++) {
        pthread_join(th[i], NULL);
        ok += c[i].status == 200;
        /* the exact run's series come first: compare them byte for byte */
        if (c[i].reply && cut && strncmp(c[i].reply, local.body, (size_t)(cut - local.body)) == 0)
            same++;
        free(c[i].reply);
    }
    CHECK(ok == N);
    CHECK(same == N);
    api_response_free(&local);
    CHECK(server_terminate(&s) == 0);
}

static void test_full_queue_and_recovery(void)
{
    test_server s;
    const char *args[] = {"--workers", "1", "--queue", "3", "--quiet", NULL};
    CHECK(server_spawn(&s, binary, args) == 0);
    enum { N = 8 };
    conc c[N];
    pthread_t th[N];
    start_posts(c, th, N, s.port, SLOW_COMPARE);
    int ok = 0, busy = 0;
    for (int i = 0; i < N; i++) {
        pthread_join(th[i], NULL);
        ok += c[i].status == 200;
        busy += c[i].status == 503 && c[i].reply && strstr(c[i].reply, "\"busy\"");
        free(c[i].reply);
    }
    CHECK(ok >= 1);
    CHECK(busy >= 1);
    CHECK(ok + busy == N);
    /* 503 carries Retry-After, and arrives at once: two held comparisons
     * fill the worker and the 3 queue places, then ask */
    pthread_t hold[2];
    conc h[2];
    for (int i = 0; i < 2; i++) {
        h[i] = (conc){.port = s.port, .body = SLOW_COMPARE};
        pthread_create(&hold[i], NULL, concurrent_post, &h[i]);
        usleep(150000);
    }
    http_reply r;
    CHECK(http_post_json(s.port, "/api/v1/compare", SLOW_COMPARE, &r) == 0);
    char ra[16];
    CHECK(r.status == 503 && http_header(&r, "Retry-After", ra, sizeof ra) == 0);
    /* refused at once: while the comparisons that fill the queue still run */
    CHECK(!atomic_load(&h[0].finished) && !atomic_load(&h[1].finished));
    http_reply_free(&r);
    for (int i = 0; i < 2; i++) {
        pthread_join(hold[i], NULL);
        CHECK(h[i].status == 200);
        free(h[i].reply);
    }
    /* recovered */
    CHECK(http_post_json(s.port, "/api/v1/compare", FIG4, &r) == 0 && r.status == 200);
    http_reply_free(&r);
    CHECK(server_terminate(&s) == 0);
}

static void test_deadline(void)
{
    test_server s;
    const char *args[] = {"--workers", "1", "--deadline", "0.2", "--quiet", NULL};
    CHECK(server_spawn(&s, binary, args) == 0);
    http_reply r;
    CHECK(http_post_json(s.port, "/api/v1/simulate", VERY_SLOW, &r) == 0);
    char buf[64];
    CHECK(r.status == 504 && strcmp(http_error_code(&r, buf, sizeof buf), "deadline_exceeded") == 0);
    /* promptly: long before the ~20 s the run would take (a hang detector) */
    CHECK(r.seconds < 10.0);
    http_reply_free(&r);
    CHECK(http_post_json(s.port, "/api/v1/compare", FIG4, &r) == 0 && r.status == 200);
    http_reply_free(&r);
    CHECK(server_terminate(&s) == 0);
}

static void test_cors_and_help(void)
{
    test_server s;
    const char *args[] = {"--cors-origin", "https://lab.example", "--quiet", NULL};
    CHECK(server_spawn(&s, binary, args) == 0);
    http_reply r;
    char v[128];
    CHECK(http_request(s.port, "OPTIONS", "/api/v1/compare", NULL, NULL, &r) == 0 && r.status == 204);
    CHECK(http_header(&r, "Access-Control-Allow-Methods", v, sizeof v) == 0 && strstr(v, "POST"));
    http_reply_free(&r);
    CHECK(http_request(s.port, "GET", "/api/v1/models", NULL, NULL, &r) == 0 && r.status == 200);
    CHECK(http_header(&r, "Access-Control-Allow-Origin", v, sizeof v) == 0 &&
          strcmp(v, "https://lab.example") == 0);
    http_reply_free(&r);
    CHECK(server_terminate(&s) == 0);
    /* without --cors-origin: no CORS header */
    const char *plain[] = {"--quiet", NULL};
    CHECK(server_spawn(&s, binary, plain) == 0);
    CHECK(http_request(s.port, "GET", "/api/v1/models", NULL, NULL, &r) == 0 && r.status == 200);
    CHECK(http_header(&r, "Access-Control-Allow-Origin", v, sizeof v) != 0);
    http_reply_free(&r);
    CHECK(server_terminate(&s) == 0);
    /* --help lists every option with its variable; a bad value exits 2 */
    char cmd[512];
    snprintf(cmd, sizeof cmd, "%s --help | grep -c -- '--[a-z-]* *MECANUM_'", binary);
    FILE *f = popen(cmd, "r");
    int n = 0;
    CHECK(f && fscanf(f, "%d", &n) == 1 && n >= 15);
    if (f)
        pclose(f);
    snprintf(cmd, sizeof cmd, "%s --workers 0 2>/dev/null", binary);
    int st = system(cmd);
    CHECK(WIFEXITED(st) && WEXITSTATUS(st) == 2);
    snprintf(cmd, sizeof cmd, "MECANUM_PORT=notaport %s 2>/dev/null", binary);
    st = system(cmd);
    CHECK(WIFEXITED(st) && WEXITSTATUS(st) == 2);
}

/* Polls /metrics until busy + queued jobs reach `jobs` (or 10 s pass). */
static int wait_in_flight(int port, int jobs)
{
    for (int i = 0; i < 1000; i++) {
        if (http_metric(port, "mecanum_queue_depth") + http_metric(port, "mecanum_workers_busy") >= jobs)
            return 0;
        usleep(10000);
    }
    return -1;
}

static void test_graceful_shutdown(void)
{
    test_server s;
    const char *args[] = {"--workers", "2", "--grace", "20", "--quiet", NULL};
    CHECK(server_spawn(&s, binary, args) == 0);
    enum { N = 3 };
    conc c[N];
    pthread_t th[N];
    start_posts(c, th, N, s.port, SLOW_COMPARE);
    CHECK(wait_in_flight(s.port, 2 * N) == 0); /* all accepted */
    CHECK(server_terminate(&s) == 0);           /* exit 0 after answering them */
    for (int i = 0; i < N; i++) {
        pthread_join(th[i], NULL);
        CHECK(c[i].status == 200);
        free(c[i].reply);
    }
    /* with no grace, in-flight work is cancelled but still answered */
    const char *args2[] = {"--workers", "1", "--grace", "0", "--quiet", NULL};
    CHECK(server_spawn(&s, binary, args2) == 0);
    conc one = {.port = s.port, .body = SLOW};
    pthread_t t1;
    pthread_create(&t1, NULL, concurrent_post, &one);
    CHECK(wait_in_flight(s.port, 1) == 0);
    CHECK(server_terminate(&s) == 0);
    pthread_join(t1, NULL);
    CHECK(one.status == 409);
    free(one.reply);
}

int main(int argc, char **argv)
{
    if (argc < 2) {
        fprintf(stderr, "usage: test_server SERVER_BINARY\n");
        return 2;
    }
    binary = argv[1];
    curl_global_init(CURL_GLOBAL_ALL);
    make_static_dir();
    test_server s;
    const char *args[] = {"--workers", "2", "--served-by", "test-replica", "--static", static_dir,
                          "--quiet", NULL};
    CHECK(server_spawn(&s, binary, args) == 0);
    test_endpoints(s.port);
    test_simulate_matches_handler(s.port);
    test_errors(s.port);
    test_static(s.port);
    CHECK(server_terminate(&s) == 0);
    test_concurrent();
    test_full_queue_and_recovery();
    test_deadline();
    test_cors_and_help();
    test_graceful_shutdown();
    char cmd[200];
    snprintf(cmd, sizeof cmd, "rm -rf %s", static_dir);
    if (system(cmd) != 0)
        fprintf(stderr, "could not remove %s\n", static_dir);
    curl_global_cleanup();
    return check_summary("test_server");
}
