/*
 * HTTP details of issue 26, over real sockets against the real server:
 *
 *  - a 304 carries no Content-Length other than the one the 200 to the
 *    same request (same Accept-Encoding) would carry (RFC 9110 8.6), for a
 *    static file, openapi.json and the presets, and the connection stays
 *    usable after it; it carries no Content-Type (RFC 9110 15.4.5);
 *  - openapi.json and the presets are cacheable: an ETag, Cache-Control
 *    without no-store, a 304 to If-None-Match, gzip to a client that asks
 *    (the gzip'd body inflates to the identity one, and openapi.json's to
 *    api/openapi.json byte for byte); a preset file added to the folder
 *    changes the presets' ETag, so the old copy is not revalidated;
 *  - a 501 (Transfer-Encoding: gzip) is counted under status="501", not
 *    "other"; mecanum_rejected_total's help names what it counts.
 * (Retry-After on every 503: tests/http_expect.h checks each 503 the tests
 * expect; /readyz during the stop: test_server.)
 * Usage: test_http_details SERVER_BINARY SOURCE_ROOT
 */
#define _GNU_SOURCE /* strcasestr */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include <curl/curl.h>

#include "check.h"
#include "gunzip.h"
#include "http_client.h"

static const char *binary, *root;

static long content_length(const http_reply *r)
{
    char v[32];
    return http_header(r, "Content-Length", v, sizeof v) == 0 ? atol(v) : -1;
}

/* GET path (gzip or not): 200 with an ETag; then the same with
 * If-None-Match: 304 with that ETag and no Content-Length but the 200's. */
static void check_revalidation(int port, const char *path, int gzip)
{
    const char *ae = gzip ? "Accept-Encoding: gzip" : "Accept-Encoding: identity";
    const char *h1[] = {ae, NULL};
    http_reply ok, nm;
    CHECK(http_request(port, "GET", path, NULL, h1, &ok) == 0 && ok.status == 200);
    char etag[96] = "", inm[128];
    CHECK(http_header(&ok, "ETag", etag, sizeof etag) == 0 && etag[0] == '"');
    snprintf(inm, sizeof inm, "If-None-Match: %s", etag);
    const char *h2[] = {ae, inm, NULL};
    CHECK(http_request(port, "GET", path, NULL, h2, &nm) == 0 && nm.status == 304 && nm.len == 0);
    char etag2[96] = "";
    CHECK(http_header(&nm, "ETag", etag2, sizeof etag2) == 0 && strcmp(etag, etag2) == 0);
    char type[64];
    CHECK(http_header(&nm, "Content-Type", type, sizeof type) != 0); /* RFC 9110 15.4.5: no representation metadata */
    const long cl = content_length(&nm);
    if (!(cl == -1 || cl == (long)ok.len))
        fprintf(stderr, "%s (%s): 304 has Content-Length %ld, the 200 had %zu bytes\n", path, ae, cl, ok.len);
    CHECK(cl == -1 || cl == (long)ok.len);
    http_reply_free(&ok);
    http_reply_free(&nm);
}

/* A 304 and then another request on one connection: both answered. */
static void check_keep_alive_after_304(int port, const char *path, const char *etag)
{
    int fd = raw_connect(NULL, port);
    char req[512], reply[8192];
    snprintf(req, sizeof req, "GET %s HTTP/1.1\r\nHost: x\r\nIf-None-Match: %s\r\n\r\n"
             "GET /healthz HTTP/1.1\r\nHost: x\r\n\r\n", path, etag);
    CHECK(fd >= 0 && raw_send_all(fd, req, strlen(req)) == 0);
    size_t got = 0;
    const double until = http_mono_s() + 10;
    while (got + 1 < sizeof reply && !strstr(reply, "\"status\":\"ok\"") && http_mono_s() < until) {
        ssize_t n = recv(fd, reply + got, sizeof reply - 1 - got, 0);
        if (n <= 0)
            break;
        got += (size_t)n;
        reply[got] = '\0';
    }
    reply[got] = '\0';
    CHECK(strncmp(reply, "HTTP/1.1 304", 12) == 0 && strstr(reply, "\"status\":\"ok\""));
    close(fd);
}

static char *read_file(const char *path, size_t *len)
{
    FILE *f = fopen(path, "rb");
    if (!f)
        return NULL;
    char *buf = malloc(1 << 20);
    *len = buf ? fread(buf, 1, 1 << 20, f) : 0;
    fclose(f);
    return buf;
}

/* Cache-Control that lets a client keep the document; gzip that inflates
 * to the identity body (and for openapi.json, to the file). */
static void check_cacheable(int port, const char *path, const char *file)
{
    const char *plain_h[] = {"Accept-Encoding: identity", NULL};
    const char *gzip_h[] = {"Accept-Encoding: gzip", NULL};
    http_reply plain, gz;
    CHECK(http_request(port, "GET", path, NULL, plain_h, &plain) == 0 && plain.status == 200);
    CHECK(http_request(port, "GET", path, NULL, gzip_h, &gz) == 0 && gz.status == 200);
    char cc[128] = "", ce[32] = "", vary[64] = "";
    CHECK(http_header(&plain, "Cache-Control", cc, sizeof cc) == 0 && !strstr(cc, "no-store"));
    CHECK(http_header(&gz, "Content-Encoding", ce, sizeof ce) == 0 && strcmp(ce, "gzip") == 0);
    CHECK(http_header(&gz, "Vary", vary, sizeof vary) == 0 && strcasestr(vary, "Accept-Encoding"));
    size_t n = 0;
    char *inflated = gunzip(gz.body, gz.len, &n);
    CHECK(inflated && n == plain.len && memcmp(inflated, plain.body, n) == 0 && gz.len < plain.len);
    if (file) {
        size_t flen = 0;
        char *want = read_file(file, &flen);
        CHECK(want && flen == plain.len && memcmp(want, plain.body, flen) == 0);
        free(want);
    }
    http_reply_free(&plain);
    http_reply_free(&gz);
    free(inflated);
}

static void etag_of(int port, const char *path, char *etag, size_t cap)
{
    http_reply r;
    etag[0] = '\0';
    if (http_request(port, "GET", path, NULL, NULL, &r) == 0)
        (void)http_header(&r, "ETag", etag, cap);
    http_reply_free(&r);
}

static void test_documents(void)
{
    char openapi[4096], statics[4096];
    snprintf(openapi, sizeof openapi, "%s/api/openapi.json", root);
    snprintf(statics, sizeof statics, "%s/static", root);
    char presets[] = "/tmp/mecanum-presets-XXXXXX";
    CHECK(mkdtemp(presets) != NULL);
    char cmd[8192];
    snprintf(cmd, sizeof cmd, "cp '%s'/presets/*.json '%s'/", root, presets);
    CHECK(system(cmd) == 0);
    const char *args[] = {"--static", statics, "--presets", presets, "--quiet", NULL};
    test_server s;
    CHECK(server_spawn(&s, binary, args) == 0);
    const char *paths[] = {"/index.html", "/api/v1/openapi.json", "/api/v1/presets"};
    for (int i = 0; i < 3; i++)
        for (int gzip = 0; gzip < 2; gzip++)
            check_revalidation(s.port, paths[i], gzip);
    check_cacheable(s.port, "/api/v1/openapi.json", openapi);
    check_cacheable(s.port, "/api/v1/presets", NULL);
    char etag[96], etag2[96];
    etag_of(s.port, "/api/v1/openapi.json", etag, sizeof etag);
    check_keep_alive_after_304(s.port, "/api/v1/openapi.json", etag);
    /* a teacher adds a scenario: the presets change, and so does their tag */
    etag_of(s.port, "/api/v1/presets", etag, sizeof etag);
    snprintf(cmd, sizeof cmd, "sed 's/\"id\": *\"[^\"]*\"/\"id\": \"added-by-test\"/' '%s'/presets/10-figure4.json > '%s'/99-added.json",
             root, presets);
    CHECK(system(cmd) == 0);
    etag_of(s.port, "/api/v1/presets", etag2, sizeof etag2);
    CHECK(etag[0] && etag2[0] && strcmp(etag, etag2) != 0);
    http_reply r;
    CHECK(http_request(s.port, "GET", "/api/v1/presets", NULL, NULL, &r) == 0 && r.status == 200 &&
          strstr(r.body, "added-by-test"));
    http_reply_free(&r);
    CHECK(server_terminate(&s) == 0);
    snprintf(cmd, sizeof cmd, "rm -rf '%s'", presets);
    CHECK(system(cmd) == 0);
}

static void test_metrics_say_what_they_count(void)
{
    const char *args[] = {"--quiet", NULL};
    test_server s;
    CHECK(server_spawn(&s, binary, args) == 0);
    int fd = raw_connect(NULL, s.port);
    const char *req = "POST /api/v1/simulate HTTP/1.1\r\nHost: x\r\nContent-Type: application/json\r\n"
                      "Transfer-Encoding: gzip\r\n\r\n";
    char reply[4096];
    CHECK(fd >= 0 && raw_send_all(fd, req, strlen(req)) == 0 && raw_read_reply(fd, 10, reply, sizeof reply) == 501);
    close(fd);
    CHECK(http_metric_await_at_least(s.port, "mecanum_http_requests_total{endpoint=\"other\",status=\"501\"}", 1, 10) == 1);
    CHECK(http_metric(s.port, "mecanum_http_requests_total{endpoint=\"other\",status=\"other\"}") == -1);
    http_reply r;
    CHECK(http_request(s.port, "GET", "/metrics", NULL, NULL, &r) == 0);
    const char *help = strstr(r.body, "# HELP mecanum_rejected_total ");
    const char *eol = help ? strchr(help, '\n') : NULL;
    CHECK(help && eol);
    if (help && eol) {
        char line[1024];
        snprintf(line, sizeof line, "%.*s", (int)(eol - help), help);
        /* what refuse_full and the sweep start count (submit.c, sweep_endpoints.c) */
        CHECK(strstr(line, "queue full") && strstr(line, "too many sweeps") && strstr(line, "memory budget") &&
              strstr(line, "this client's") && strstr(line, "shutting down"));
    }
    http_reply_free(&r);
    CHECK(server_terminate(&s) == 0);
}

int main(int argc, char **argv)
{
    if (argc < 3) {
        fprintf(stderr, "usage: test_http_details SERVER_BINARY SOURCE_ROOT\n");
        return 2;
    }
    binary = argv[1];
    root = argv[2];
    curl_global_init(CURL_GLOBAL_DEFAULT);
    test_documents();
    test_metrics_say_what_they_count();
    curl_global_cleanup();
    return check_summary("test_http_details");
}
