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
#define _GNU_SOURCE /* strcasestr */
#include <cjson/cJSON.h>
#include <curl/curl.h>
#include <sundials/sundials_config.h> /* SUNDIALS_VERSION, for mecanum_build_info */
#include <pthread.h>
#include <signal.h>
#include <stdatomic.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>
#include <zlib.h>

#include "catalog.h"
#include "characterize_api.h"
#include "check.h"
#include "gunzip.h"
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
#define FIG4_ONE "{\"torques\":{\"type\":\"constant\",\"values\":[0.05,0.25,-0.05,0.2]},\"t_end\":2,\"samples\":201}"
/* a large response: three models x 40000 samples */
#define BIG_COMPARE "{\"models\":[\"exact\",\"approximate\",\"approximate_nonholonomic\"],\"torques\":{\"type\":\"constant\",\"values\":[0.05,0.25,-0.05,0.2]},\"t_end\":2,\"samples\":40000}"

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
    CHECK(cJSON_GetArraySize(presets) >= 6); /* the shipped folder; tests/test_catalog.c counts them */
    if (cJSON_GetArraySize(cJSON_GetObjectItem(j, "skipped")) != 0)
        fprintf(stderr, "presets skipped: %.600s\n", r.body);
    CHECK(cJSON_GetArraySize(cJSON_GetObjectItem(j, "skipped")) == 0);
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
    CHECK(examples == 7); /* 2 simulate, 3 compare (one with output), 2 sweep */
    cJSON_Delete(j);
    http_reply_free(&r);

    CHECK(http_request(port, "GET", "/metrics", NULL, NULL, &r) == 0 && r.status == 200);
    CHECK(strstr(r.body, "mecanum_http_requests_total{endpoint=\"compare\",status=\"200\"}") != NULL);
    CHECK(strstr(r.body, "mecanum_simulation_seconds_bucket{le=\"+Inf\"}") != NULL);
    CHECK(strstr(r.body, "mecanum_queue_depth 0") != NULL);
    /* the SUNDIALS these tests were compiled against, source-built or not */
    CHECK(strstr(r.body, "\nmecanum_build_info{sundials=\"" SUNDIALS_VERSION "\",sundials_build=\"source-O3\",sundials_optimised=\"yes\"} 1\n") != NULL ||
          strstr(r.body, "\nmecanum_build_info{sundials=\"" SUNDIALS_VERSION "\",sundials_build=\"system\",sundials_optimised=\"no\"} 1\n") != NULL);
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

/* POST /api/v1/characterize answers what the CLI's handler does (the
 * constants' physics: test_characterize.c), and /metrics counts it. */
static void test_characterize_endpoint(int port)
{
    const char *req = "{\"models\":[\"exact\"],\"drive\":{\"motor\":{\"nominal_voltage\":12,"
                      "\"stall_torque\":2.425,\"stall_current\":133,\"free_current\":2.7,"
                      "\"free_speed\":556.06,\"gear_ratio\":10.71}},\"tests\":{\"sample_rate\":200}}";
    http_reply r;
    CHECK(http_post_json(port, "/api/v1/characterize", req, &r) == 0 && r.status == 200);
    api_limits lim;
    api_limits_default(&lim);
    api_response local;
    CHECK(api_characterize_handle(req, strlen(req), &lim, &local) == 0 && local.status == 200);
    CHECK(r.body && local.body && strcmp(r.body, local.body) == 0);
    api_response_free(&local);
    http_reply_free(&r);
    CHECK(http_metric_await_at_least(
              port, "mecanum_http_requests_total{endpoint=\"characterize\",status=\"200\"}", 1, 10) >= 1);
}

/* The reply to body with and without Accept-Encoding `ae`; checks the
 * headers and returns the decoded body of the gzip'd one (NULL if it was
 * not gzip'd), the identity one in *plain. */
static char *both_ways(int port, const char *path, const char *body, const char *ae, http_reply *plain,
                       size_t *len)
{
    static const char *const identity[] = {"Content-Type: application/json", NULL};
    const char *with[] = {"Content-Type: application/json", ae, NULL};
    CHECK(http_request(port, "POST", path, body, identity, plain) == 0 && plain->status == 200);
    char v[128];
    CHECK(http_header(plain, "Content-Encoding", v, sizeof v) != 0); /* none without the header */
    CHECK(http_header(plain, "Vary", v, sizeof v) == 0 && strstr(v, "Accept-Encoding"));
    http_reply z;
    CHECK(http_request(port, "POST", path, body, with, &z) == 0 && z.status == 200);
    CHECK(http_header(&z, "Vary", v, sizeof v) == 0 && strstr(v, "Accept-Encoding"));
    char *out = NULL;
    if (http_header(&z, "Content-Encoding", v, sizeof v) == 0) {
        CHECK(strcmp(v, "gzip") == 0);
        CHECK(z.len < plain->len);
        out = gunzip(z.body, z.len, len);
        CHECK(out != NULL);
    }
    http_reply_free(&z);
    return out;
}

/* JSON and CSV replies gzip'd when asked, decoding to the identity reply;
 * not without Accept-Encoding or with q=0; errors plain; budget balanced. */
static void test_gzip_replies(int port)
{
    const char *sim = "{\"torques\":{\"type\":\"constant\",\"values\":[0.05,0.25,-0.05,0.2]},\"t_end\":10,\"samples\":1001}";
    http_reply plain;
    size_t n = 0;
    char *json = both_ways(port, "/api/v1/simulate", sim, "Accept-Encoding: gzip, deflate", &plain, &n);
    /* identical up to the stats block (its wall time differs per run) */
    const char *a = json ? strstr(json, "\"stats\"") : NULL, *b = strstr(plain.body, "\"stats\"");
    CHECK(a && b && a - json == b - plain.body && memcmp(json, plain.body, (size_t)(a - json)) == 0);
    free(json);
    http_reply_free(&plain);
    /* CSV has no timings: byte for byte */
    char *csv = both_ways(port, "/api/v1/compare?format=csv", FIG4, "Accept-Encoding: br;q=1, gzip;q=0.5", &plain, &n);
    CHECK(csv && n == plain.len && memcmp(csv, plain.body, n) == 0);
    free(csv);
    http_reply_free(&plain);
    /* refused coding: identity */
    CHECK(both_ways(port, "/api/v1/compare", FIG4, "Accept-Encoding: gzip;q=0", &plain, &n) == NULL);
    http_reply_free(&plain);
    /* a synchronous sweep's grid */
    const char *sweep = "{\"base\":{\"torques\":{\"type\":\"constant\",\"values\":[0.1,0,0,0.1]},\"t_end\":1,"
                        "\"samples\":11},\"parameters\":[{\"path\":\"/torques/values/1\",\"from\":-0.1,\"to\":0.1,"
                        "\"steps\":40}]}";
    char *grid = both_ways(port, "/api/v1/sweep", sweep, "Accept-Encoding: gzip", &plain, &n);
    cJSON *g = grid ? cJSON_Parse(grid) : NULL, *p = cJSON_Parse(plain.body);
    CHECK(g && p && cJSON_Compare(cJSON_GetObjectItem(g, "grid"), cJSON_GetObjectItem(p, "grid"), 1));
    cJSON_Delete(g);
    cJSON_Delete(p);
    free(grid);
    http_reply_free(&plain);
    /* a kept job's result: gzip'd once when it finished, picked per GET;
     * HEAD gives GET's headers */
    static const char *const async_h[] = {"Content-Type: application/json", "Prefer: respond-async", NULL};
    CHECK(http_request(port, "POST", "/api/v1/sweep", sweep, async_h, &plain) == 0 && plain.status == 202);
    char where[128] = "", url[160], state[64] = "";
    http_header(&plain, "Location", where, sizeof where);
    http_reply_free(&plain);
    for (int i = 0; i < 1200 && strcmp(state, "done") != 0; i++) { /* polls the job's state, 60 s at most */
        http_reply j;
        if (http_request(port, "GET", where, NULL, NULL, &j) == 0 && j.status == 200) {
            cJSON *o = cJSON_Parse(j.body);
            const cJSON *st = cJSON_GetObjectItem(o, "status");
            snprintf(state, sizeof state, "%s", cJSON_IsString(st) ? st->valuestring : "");
            cJSON_Delete(o);
        }
        http_reply_free(&j);
        if (strcmp(state, "done") != 0)
            usleep(50000);
    }
    CHECK(strcmp(state, "done") == 0);
    snprintf(url, sizeof url, "%s/result", where);
    static const char *const gz_get[] = {"Accept-Encoding: gzip", NULL};
    http_reply zr, head;
    CHECK(http_request(port, "GET", url, NULL, NULL, &plain) == 0 && plain.status == 200);
    CHECK(http_request(port, "GET", url, NULL, gz_get, &zr) == 0 && zr.status == 200);
    CHECK(http_request(port, "HEAD", url, NULL, gz_get, &head) == 0 && head.status == 200);
    char enc[32] = "", hl[32] = "", gl[32] = "";
    CHECK(http_header(&zr, "Content-Encoding", enc, sizeof enc) == 0 && strcmp(enc, "gzip") == 0);
    CHECK(http_header(&plain, "Content-Encoding", enc, sizeof enc) != 0);
    CHECK(http_header(&head, "Content-Encoding", enc, sizeof enc) == 0 && strcmp(enc, "gzip") == 0);
    CHECK(http_header(&head, "Content-Length", hl, sizeof hl) == 0 && http_header(&zr, "Content-Length", gl, sizeof gl) == 0 &&
          strcmp(hl, gl) == 0);
    char *kept = gunzip(zr.body, zr.len, &n);
    CHECK(kept && n == plain.len && memcmp(kept, plain.body, n) == 0); /* stored once: byte for byte */
    free(kept);
    http_reply_free(&zr);
    http_reply_free(&head);
    http_reply_free(&plain);
    /* errors stay plain, and so do HEAD refusals */
    static const char *const gz_bad[] = {"Content-Type: application/json", "Accept-Encoding: gzip", NULL};
    http_reply r;
    char v[64];
    CHECK(http_request(port, "POST", "/api/v1/simulate", "{\"samples\":1}", gz_bad, &r) == 0 && r.status == 422);
    CHECK(http_header(&r, "Content-Encoding", v, sizeof v) != 0 && strstr(r.body, "\"error\""));
    http_reply_free(&r);
    CHECK(http_request(port, "HEAD", "/api/v1/simulate", NULL, gz_bad, &r) == 0 && r.status == 405);
    CHECK(http_header(&r, "Content-Encoding", v, sizeof v) != 0);
    http_reply_free(&r);
    CHECK(http_metric(port, "mecanum_budget_used_bytes") == 0);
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

static size_t discard_body(char *p, size_t size, size_t n, void *ud)
{
    (void)p, (void)ud;
    return size * n;
}

/* One curl handle through GETs, HEADs, static files and error replies (GET
 * and POST): every one reuses the first connection (keep-alive), so curl
 * opens exactly one. */
/* Every number of a reply in its shortest round-trip form (api/dtoa.h):
 * the solver's tolerances too (issue 23: atol was 9.9999999999999998e-13). */
static void test_shortest_numbers(int port)
{
    http_reply r;
    CHECK(http_post_json(port, "/api/v1/simulate",
                         "{\"t_end\":1,\"samples\":3,\"torques\":{\"type\":\"constant\",\"values\":[0.05,0.25,-0.05,0.2]},"
                         "\"solver\":{\"rtol\":1e-6,\"atol\":1e-12}}",
                         &r) == 0);
    const int ok = r.status == 200 && strstr(r.body, "\"rtol\":1e-6,") &&
                   strstr(r.body, "\"atol\":1e-12,");
    if (!ok)
        fprintf(stderr, "stats not in the shortest form: %.200s\n", r.body ? strstr(r.body, "\"stats\"") : "");
    CHECK(ok);
    http_reply_free(&r);
}

static void test_keep_alive(int port)
{
    CURL *h = curl_easy_init();
    CHECK(h != NULL);
    if (!h)
        return;
    static const struct {
        const char *method, *path, *body;
        long status;
    } steps[] = {
        {"GET", "/healthz", NULL, 200},          {"GET", "/api/v1/models", NULL, 200},
        {"HEAD", "/api/v1/limits", NULL, 200},   {"GET", "/", NULL, 200},
        {"GET", "/js/app.js", NULL, 200},        {"GET", "/no-such-file", NULL, 404},
        {"GET", "/api/v1/nothing", NULL, 404},   {"DELETE", "/healthz", NULL, 405},
        {"POST", "/api/v1/nothing", "{}", 404},  {"POST", "/healthz", "{}", 405},
        {"POST", "/api/v1/simulate", "{", 400},  {"POST", "/api/v1/compare", FIG4, 200},
        {"GET", "/metrics", NULL, 200},
    };
    struct curl_slist *hdr = curl_slist_append(NULL, "Content-Type: application/json");
    long connects = 0;
    char url[256];
    for (size_t i = 0; i < sizeof steps / sizeof steps[0]; i++) {
        snprintf(url, sizeof url, "http://127.0.0.1:%d%s", port, steps[i].path);
        curl_easy_setopt(h, CURLOPT_URL, url);
        curl_easy_setopt(h, CURLOPT_CUSTOMREQUEST, steps[i].method);
        curl_easy_setopt(h, CURLOPT_NOBODY, strcmp(steps[i].method, "HEAD") == 0 ? 1L : 0L);
        curl_easy_setopt(h, CURLOPT_POSTFIELDS, steps[i].body);
        if (!steps[i].body)
            curl_easy_setopt(h, CURLOPT_HTTPGET, strcmp(steps[i].method, "HEAD") == 0 ? 0L : 1L);
        curl_easy_setopt(h, CURLOPT_HTTPHEADER, hdr);
        curl_easy_setopt(h, CURLOPT_WRITEFUNCTION, discard_body);
        curl_easy_setopt(h, CURLOPT_TIMEOUT, 30L);
        long status = 0, n = 0;
        CURLcode rc = curl_easy_perform(h);
        curl_easy_getinfo(h, CURLINFO_RESPONSE_CODE, &status);
        curl_easy_getinfo(h, CURLINFO_NUM_CONNECTS, &n);
        connects += n;
        if (rc != CURLE_OK || status != steps[i].status || (i > 0 && n != 0))
            fprintf(stderr, "keep-alive step %zu: %s %s: curl %d, status %ld (want %ld), new connections %ld\n", i,
                    steps[i].method, steps[i].path, (int)rc, status, steps[i].status, n);
        CHECK(rc == CURLE_OK && status == steps[i].status);
    }
    CHECK(connects == 1);
    curl_slist_free_all(hdr);
    curl_easy_cleanup(h);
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

/* Queued + busy jobs from ONE /metrics reply (the pool reports both under
 * its lock; two replies could count a job that moved between them twice). */
static long in_flight(int port)
{
    http_reply r;
    if (http_request(port, "GET", "/metrics", NULL, NULL, &r) != 0)
        return -1;
    long n = 0;
    const char *const keys[] = {"\nmecanum_queue_depth ", "\nmecanum_workers_busy "};
    for (int i = 0; i < 2; i++) {
        const char *p = strstr(r.body, keys[i]);
        n += p ? atol(p + strlen(keys[i])) : 0;
    }
    http_reply_free(&r);
    return n;
}

/* Polls /metrics until busy + queued jobs reach `jobs` (or 30 s pass). */
static int wait_in_flight(int port, int jobs)
{
    for (int i = 0; i < 3000; i++) {
        if (in_flight(port) >= jobs)
            return 0;
        usleep(10000);
    }
    return -1;
}

static void test_full_queue_and_recovery(void)
{
    test_server s;
    const char *args[] = {"--workers", "1", "--queue", "3", "--deadline", "600", "--quiet", NULL};
    CHECK(server_spawn(&s, binary, args) == 0);
    enum { N = 8 };
    conc c[N];
    pthread_t th[N];
    start_posts(c, th, N, s.port, SLOW_COMPARE);
    int ok = 0, busy = 0;
    for (int i = 0; i < N; i++) {
        pthread_join(th[i], NULL);
        ok += c[i].status == 200;
        int is_busy = c[i].status == 503 && c[i].reply && strstr(c[i].reply, "\"busy\"");
        busy += is_busy;
        if (c[i].status != 200 && !is_busy)
            fprintf(stderr, "full queue: compare %d answered %ld: %.200s\n", i, c[i].status,
                    c[i].reply ? c[i].reply : "(no reply)");
        free(c[i].reply);
    }
    CHECK(ok >= 1);
    CHECK(busy >= 1);
    CHECK(ok + busy == N);
    /* 503 carries Retry-After, and arrives at once: two held comparisons
     * fill the worker and the 3 queue places, then ask.  The worker counts
     * itself idle only after it resumed the last reply, so wait for that:
     * otherwise "busy >= 1" below could be the last compare's worker. */
    CHECK(http_metric_await_at_most(s.port, "mecanum_workers_busy", 0, 30) == 0);
    pthread_t hold[2];
    conc h[2];
    for (int i = 0; i < 2; i++) {
        h[i] = (conc){.port = s.port, .body = SLOW_COMPARE};
        pthread_create(&hold[i], NULL, concurrent_post, &h[i]);
        CHECK(wait_in_flight(s.port, 2 * (i + 1)) == 0); /* its two models are in */
        /* and the worker has taken the first: only then do the second's
         * two fit beside the first's other model in the 3 places */
        if (i == 0)
            CHECK(http_metric_await_at_least(s.port, "mecanum_workers_busy", 1, 30) >= 1);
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
        if (h[i].status != 200)
            fprintf(stderr, "full queue: held compare %d answered %ld: %.200s\n", i, h[i].status,
                    h[i].reply ? h[i].reply : "(no reply)");
        CHECK(h[i].status == 200);
        free(h[i].reply);
    }
    /* recovered */
    int recovered = http_post_json(s.port, "/api/v1/compare", FIG4, &r) == 0 && r.status == 200;
    if (!recovered)
        fprintf(stderr, "after the full queue: %ld %.300s\n", r.status, r.body ? r.body : "");
    CHECK(recovered);
    http_reply_free(&r);
    CHECK(server_terminate(&s) == 0);
}

static void test_deadline(void)
{
    test_server s;
    /* The deadline runs from the request's headers, and a model that cannot
     * START in time is refused 503 (busy), not 504: 0.5 s leaves room for a
     * loaded machine, and stays well inside the ~2 s after which the step
     * cap would end the run with a 422. */
    const char *args[] = {"--workers", "1", "--deadline", "0.5", "--quiet", NULL};
    CHECK(server_spawn(&s, binary, args) == 0);
    http_reply r;
    CHECK(http_post_json(s.port, "/api/v1/simulate", VERY_SLOW, &r) == 0);
    char buf[64];
    /* the deadline stopped the run: one that ran to its end answers 200 */
    CHECK(r.status == 504 && strcmp(http_error_code(&r, buf, sizeof buf), "deadline_exceeded") == 0);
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
    /* the page's queue place (X-Request-Id) works cross-origin too */
    CHECK(http_header(&r, "Access-Control-Allow-Headers", v, sizeof v) == 0 && strstr(v, "X-Request-Id"));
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

/* The shutdown and queue tests hold "1 s" simulations that take ten times
 * that on a loaded CI machine: --grace and --deadline far above it keep
 * them testing the protocol, not the machine's speed. */
static void test_graceful_shutdown(void)
{
    test_server s;
    const char *args[] = {"--workers", "2", "--grace", "120", "--deadline", "600", "--quiet", NULL};
    CHECK(server_spawn(&s, binary, args) == 0);
    enum { N = 3 };
    conc c[N];
    pthread_t th[N];
    start_posts(c, th, N, s.port, SLOW_COMPARE);
    CHECK(wait_in_flight(s.port, 2 * N) == 0); /* all accepted */
    CHECK(server_terminate(&s) == 0);           /* exit 0 after answering them */
    for (int i = 0; i < N; i++) {
        pthread_join(th[i], NULL);
        if (c[i].status != 200)
            fprintf(stderr, "graceful stop: compare %d answered %ld: %.200s\n", i, c[i].status,
                    c[i].reply ? c[i].reply : "(no reply)");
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
    /* cancelled by the shutdown, not by the client: retryable */
    CHECK(one.status == 503 && one.reply && strstr(one.reply, "\"shutting_down\""));
    free(one.reply);
}

/* A request that arrives after the stop began, on a connection opened
 * before (keep-alive), is refused 503 shutting_down, not queued behind the
 * closing pool; the in-flight one is still answered; exit 0.  /readyz,
 * once the stop began, answers 503 with Retry-After like every 503. */
static void test_shutdown_late_request(void)
{
    test_server s;
    const char *args[] = {"--workers", "1", "--grace", "120", "--deadline", "600", "--quiet", NULL};
    CHECK(server_spawn(&s, binary, args) == 0);
    int fd = raw_connect(NULL, s.port);
    char reply[8192];
    const char *ready = "GET /readyz HTTP/1.1\r\nHost: x\r\n\r\n";
    CHECK(fd >= 0 && raw_send_all(fd, ready, strlen(ready)) == 0 && raw_read_reply(fd, 10, reply, sizeof reply) == 200);
    conc one = {.port = s.port, .body = SLOW_COMPARE};
    pthread_t t1;
    pthread_create(&t1, NULL, concurrent_post, &one);
    CHECK(wait_in_flight(s.port, 2) == 0);
    kill(s.pid, SIGTERM);
    int st = 200;
    for (int i = 0; i < 10000 && st == 200; i++) /* until the stop has begun (step 1) */
        st = raw_send_all(fd, ready, strlen(ready)) == 0 ? raw_read_reply(fd, 10, reply, sizeof reply) : 0;
    CHECK(st == 503 && strcasestr(reply, "\r\nRetry-After: 5\r\n")); /* as every 503 (issue 26) */
    char post[512];
    int n = snprintf(post, sizeof post, "POST /api/v1/simulate HTTP/1.1\r\nHost: x\r\nContent-Type: application/json\r\n"
                     "Content-Length: %zu\r\n\r\n%s", strlen(FIG4_ONE), FIG4_ONE);
    st = raw_send_all(fd, post, (size_t)n) == 0 ? raw_read_reply(fd, 30, reply, sizeof reply) : 0;
    CHECK(st == 503 && strstr(reply, "\"shutting_down\"") && strcasestr(reply, "\r\nRetry-After:"));
    close(fd);
    CHECK(!atomic_load(&one.finished)); /* refused while the earlier one still ran */
    CHECK(server_terminate(&s) == 0);
    pthread_join(t1, NULL);
    CHECK(one.status == 200);
    free(one.reply);
}

typedef struct slow_download {
    int port;
    const char *body;
    atomic_size_t received;
    long status;
    int curl_code;
    long rate; /* bytes/s the client reads at; 0: 4 MB/s */
} slow_download;

static size_t count_bytes(char *p, size_t size, size_t n, void *ud)
{
    (void)p;
    slow_download *d = ud;
    atomic_fetch_add(&d->received, size * n);
    return size * n;
}

static void *download_slowly(void *arg);

/* Starts download_slowly on a thread; returns once the first bytes are in. */
static void download_begin(slow_download *d, pthread_t *t)
{
    pthread_create(t, NULL, download_slowly, d);
    while (atomic_load(&d->received) == 0 && d->curl_code == 0 && d->status == 0)
        usleep(1000);
}

static void *download_slowly(void *arg)
{
    slow_download *d = arg;
    CURL *h = curl_easy_init();
    char url[128];
    snprintf(url, sizeof url, "http://127.0.0.1:%d/api/v1/compare", d->port);
    struct curl_slist *hdr = curl_slist_append(NULL, "Content-Type: application/json");
    curl_easy_setopt(h, CURLOPT_URL, url);
    curl_easy_setopt(h, CURLOPT_POSTFIELDS, d->body);
    curl_easy_setopt(h, CURLOPT_HTTPHEADER, hdr);
    curl_easy_setopt(h, CURLOPT_WRITEFUNCTION, count_bytes);
    curl_easy_setopt(h, CURLOPT_WRITEDATA, d);
    curl_easy_setopt(h, CURLOPT_MAX_RECV_SPEED_LARGE, (curl_off_t)(d->rate ? d->rate : 4 << 20));
    curl_easy_setopt(h, CURLOPT_TIMEOUT, 120L);
    d->curl_code = (int)curl_easy_perform(h);
    curl_easy_getinfo(h, CURLINFO_RESPONSE_CODE, &d->status);
    curl_slist_free_all(hdr);
    curl_easy_cleanup(h);
    return NULL;
}

/* A response being sent when the stop begins gets --grace to finish: a
 * ~25 MB compare read at 4 MB/s (several seconds, more than the fixed 2 s
 * that used to cut it) arrives whole. */
static void test_shutdown_while_sending(void)
{
    test_server s;
    const char *args[] = {"--workers", "2", "--grace", "60", "--quiet", NULL};
    CHECK(server_spawn(&s, binary, args) == 0);
    slow_download d = {.port = s.port, .body = BIG_COMPARE};
    pthread_t t;
    download_begin(&d, &t);
    kill(s.pid, SIGTERM);
    pthread_join(t, NULL);
    size_t got = atomic_load(&d.received);
    printf("# shutdown while sending: %zu bytes received after SIGTERM at the first byte, curl %d, status %ld\n", got,
           d.curl_code, d.status);
    CHECK(d.curl_code == 0 && d.status == 200 && got > (8u << 20));
    CHECK(server_terminate(&s) == 0);
}

/* Static files are gzip'd at start, never on libmicrohttpd's thread (issue
 * 23): a /healthz beside the first gzip'd fetch of an 8 MB script does not
 * wait for its compression (~0.5 s at level 6), and a file edited after
 * start goes plain. */
typedef struct healthz_loop {
    int port;
    atomic_int stop;
    double worst_s;
} healthz_loop;

static void *healthz_thread(void *arg)
{
    healthz_loop *h = arg;
    while (!atomic_load(&h->stop)) {
        http_reply r;
        if (http_request(h->port, "GET", "/healthz", NULL, NULL, &r) == 0) {
            h->worst_s = r.seconds > h->worst_s ? r.seconds : h->worst_s;
            http_reply_free(&r);
        }
    }
    return NULL;
}

static void test_static_gzip_at_start(void)
{
    char dir[] = "/tmp/mecanum-static-XXXXXX", path[64];
    CHECK(mkdtemp(dir) != NULL);
    snprintf(path, sizeof path, "%s/big.js", dir);
    FILE *f = fopen(path, "w");
    CHECK(f != NULL);
    unsigned x = 12345;
    for (int i = 0; i < (8 << 20) / 16; i++) { /* text that compresses, slowly */
        x = x * 1103515245u + 12345u;
        fprintf(f, "v%08x=%05u;\n", x, (x >> 7) % 99991);
    }
    fclose(f);
    test_server s;
    const char *args[] = {"--static", dir, "--quiet", NULL};
    CHECK(server_spawn(&s, binary, args) == 0);
    healthz_loop h = {.port = s.port};
    pthread_t t;
    pthread_create(&t, NULL, healthz_thread, &h);
    const char *gz[] = {"Accept-Encoding: gzip", NULL};
    http_reply r;
    char enc[32] = "";
    CHECK(http_request(s.port, "GET", "/big.js", NULL, gz, &r) == 0 && r.status == 200);
    http_header(&r, "Content-Encoding", enc, sizeof enc);
    const double fetch = r.seconds;
    http_reply_free(&r);
    atomic_store(&h.stop, 1);
    pthread_join(t, NULL);
    fprintf(stderr, "first gzip'd fetch of 8 MB: %.3f s; /healthz's worst beside it: %.1f ms\n", fetch,
            1e3 * h.worst_s);
    CHECK(strcmp(enc, "gzip") == 0);
    CHECK(h.worst_s < 0.3); /* compressing it there took 0.85 s */
    f = fopen(path, "a"); /* a new version: plain until the next start */
    CHECK(f != NULL);
    fputs("var edited = 1;\n", f);
    fclose(f);
    enc[0] = '\0';
    CHECK(http_request(s.port, "GET", "/big.js", NULL, gz, &r) == 0 && r.status == 200);
    http_header(&r, "Content-Encoding", enc, sizeof enc);
    CHECK(enc[0] == '\0' && strstr(r.body, "var edited = 1;"));
    http_reply_free(&r);
    CHECK(server_terminate(&s) == 0);
    unlink(path);
    rmdir(dir);
}

/* What docs/server.md promises a slow reader at SIGTERM: --grace from the
 * signal, not from its progress; then the download is cut (the client sees
 * a short body) and the server exits: the ~40 MB compare read at 1 MB/s
 * (slow enough that the socket buffers cannot hold the rest) with --grace 1
 * is cut, and the stop takes about a second, not forty. */
static void test_shutdown_cuts_slow_download(void)
{
    test_server s;
    const char *args[] = {"--workers", "2", "--grace", "1", "--quiet", NULL};
    CHECK(server_spawn(&s, binary, args) == 0);
    slow_download d = {.port = s.port, .body = BIG_COMPARE, .rate = 1 << 20};
    pthread_t t;
    download_begin(&d, &t);
    const double a = http_mono_s();
    const int rc = server_terminate(&s);
    const double stop_s = http_mono_s() - a;
    pthread_join(t, NULL);
    const size_t got = atomic_load(&d.received);
    printf("# shutdown with --grace 1 while a slow reader downloads: stopped in %.2f s, %zu bytes arrived, curl %d\n",
           stop_s, got, d.curl_code);
    CHECK(rc == 0 && stop_s < 1 + 2.5);
    CHECK(d.curl_code != 0 && got < (38u << 20)); /* cut: fewer bytes than the reply's 40 MB */
}

/* --api-gzip 0: replies stay identity even for a client that asks. */
static void test_gzip_off(void)
{
    test_server s;
    const char *args[] = {"--workers", "1", "--api-gzip", "0", "--quiet", NULL};
    CHECK(server_spawn(&s, binary, args) == 0);
    http_reply plain;
    size_t n = 0;
    CHECK(both_ways(s.port, "/api/v1/compare", FIG4, "Accept-Encoding: gzip", &plain, &n) == NULL);
    http_reply_free(&plain);
    CHECK(server_terminate(&s) == 0);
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
    test_characterize_endpoint(s.port);
    test_errors(s.port);
    test_static(s.port);
    test_shortest_numbers(s.port);
    test_keep_alive(s.port);
    test_gzip_replies(s.port);
    CHECK(server_terminate(&s) == 0);
    test_gzip_off();
    test_static_gzip_at_start();
    test_concurrent();
    test_full_queue_and_recovery();
    test_deadline();
    test_cors_and_help();
    test_graceful_shutdown();
    test_shutdown_late_request();
    test_shutdown_while_sending();
    test_shutdown_cuts_slow_download();
    char cmd[200];
    snprintf(cmd, sizeof cmd, "rm -rf %s", static_dir);
    if (system(cmd) != 0)
        fprintf(stderr, "could not remove %s\n", static_dir);
    curl_global_cleanup();
    return check_summary("test_server");
}
