/*
 * Divergence-map sweeps over real HTTP (POST /api/v1/sweep, /api/v1/jobs):
 *   - a synchronous sweep's cells equal the final-position divergence
 *     computed here from single /compare runs of the same scenarios;
 *   - the paper's coincidence line (M1 = M4, M2 = M3, eq. (68)/(79)) gives
 *     zero divergence to solver tolerance, the cells off it do not;
 *   - job lifecycle: 202 + Location, progress that only grows to 1, a result
 *     identical to the synchronous answer, DELETE cancelling a running job
 *     and freeing the workers, 204 for a finished one, expiry, limits
 *     (points, sweeps at once, jobs kept), deadlines, and bad requests;
 *   - fair sharing: a single compare is answered while a big sweep runs,
 *     and two sweeps progress together;
 *   - shutdown with a sweep waiting and a job running: 503 and exit 0.
 *
 * Usage: test_sweeps SERVER_BINARY
 */
#include <cjson/cJSON.h>
#include <curl/curl.h>
#include <math.h>
#include <pthread.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "check.h"
#include "http_client.h"
#include "http_expect.h"

static const char *binary;

#define BASE "{\"models\":[\"exact\",\"approximate\"],\"torques\":{\"type\":\"constant\",\"values\":[0.05,0.25,-0.05,0.2]},\"t_end\":3,\"samples\":31}"
/* M2 = M3 swept on both axes with M1 = M4: the diagonal is the coincidence line */
#define DIAG "{\"base\":{\"torques\":{\"type\":\"constant\",\"values\":[0.1,0,0,0.1]},\"t_end\":3,\"samples\":31," \
             "\"solver\":{\"rtol\":1e-10,\"atol\":1e-13}},\"parameters\":[" \
             "{\"path\":\"/torques/values/1\",\"values\":[-0.1,0,0.1]},{\"path\":\"/torques/values/2\",\"values\":[-0.1,0,0.1]}]," \
             "\"metric\":\"max_position\"}"
/* 1600 points of ~1 ms each: long enough to watch, cancel and share */
#define BIG "{\"base\":" BASE ",\"parameters\":[{\"path\":\"/torques/values/0\",\"from\":-0.2,\"to\":0.2,\"steps\":40}," \
            "{\"path\":\"/torques/values/3\",\"from\":-0.2,\"to\":0.2,\"steps\":40}]}"
/* ~1 s of solver work per point (a 1 kHz sine caps the step) */
#define SLOW_BASE "{\"t_end\":20,\"samples\":3,\"torques\":{\"type\":\"sine\",\"amplitude\":[0.1,0.1,0.1,0.1],\"frequency\":[1000,1000,1000,1000]}}"
#define SLOW_SWEEP "{\"base\":" SLOW_BASE ",\"parameters\":[{\"path\":\"/initial/omega\",\"from\":0,\"to\":1,\"steps\":8}]}"
/* ~8 s of work in 80 points of ~0.1 s: anything queued waits little */
#define LONG_SWEEP "{\"base\":{\"t_end\":2,\"samples\":3,\"torques\":{\"type\":\"sine\",\"amplitude\":[0.1,0.1,0.1,0.1]," \
                   "\"frequency\":[1000,1000,1000,1000]}},\"parameters\":[{\"path\":\"/initial/omega\",\"from\":0,\"to\":1,\"steps\":80}]}"

/* ~16 s of work in 160 points of ~0.1 s */
#define LONGER_SWEEP "{\"base\":{\"t_end\":2,\"samples\":3,\"torques\":{\"type\":\"sine\",\"amplitude\":[0.1,0.1,0.1,0.1]," \
                     "\"frequency\":[1000,1000,1000,1000]}},\"parameters\":[{\"path\":\"/initial/omega\",\"from\":0,\"to\":1,\"steps\":160}]}"

static const char *const ASYNC[] = {"Prefer: respond-async", "Content-Type: application/json", NULL};

static cJSON *parse(const http_reply *r)
{
    return cJSON_ParseWithLength(r->body, r->len);
}

static double num(const cJSON *o, const char *k)
{
    const cJSON *v = cJSON_GetObjectItemCaseSensitive(o, k);
    return cJSON_IsNumber(v) ? v->valuedouble : NAN;
}

static const char *str(const cJSON *o, const char *k)
{
    const cJSON *v = cJSON_GetObjectItemCaseSensitive(o, k);
    return cJSON_IsString(v) ? v->valuestring : "";
}

/* POSTs an async sweep; returns 0 and the job path in loc. */
static int start_job(int port, const char *body, char *loc, size_t cap)
{
    http_reply r;
    if (http_request(port, "POST", "/api/v1/sweep", body, ASYNC, &r) != 0)
        return -1;
    int ok = r.status == 202 && http_header(&r, "Location", loc, cap) == 0;
    if (!ok)
        fprintf(stderr, "start_job: %ld %s\n", r.status, r.body);
    http_reply_free(&r);
    return ok ? 0 : -1;
}

/* GET the job; fills status string and progress; returns the HTTP status. */
static long job_state(int port, const char *loc, char *status, size_t cap, double *progress, double *done)
{
    http_reply r;
    if (http_request(port, "GET", loc, NULL, NULL, &r) != 0)
        return -1;
    cJSON *j = parse(&r);
    snprintf(status, cap, "%s", str(j, "status"));
    if (progress)
        *progress = num(j, "progress");
    if (done)
        *done = num(j, "points_done");
    cJSON_Delete(j);
    long st = r.status;
    http_reply_free(&r);
    return st;
}

static int wait_status(int port, const char *loc, const char *want)
{
    char st[32];
    for (int i = 0; i < 3000; i++) {
        if (job_state(port, loc, st, sizeof st, NULL, NULL) != 200)
            return -1;
        if (strcmp(st, want) == 0)
            return 0;
        usleep(10000);
    }
    return -1;
}

static double final_divergence_by_compare(int port, double m0, double m3)
{
    char body[512];
    snprintf(body, sizeof body,
             "{\"models\":[\"exact\",\"approximate\"],\"torques\":{\"type\":\"constant\","
             "\"values\":[%.17g,0.25,-0.05,%.17g]},\"t_end\":3,\"samples\":31}", m0, m3);
    http_reply r;
    CHECK(http_post_json(port, "/api/v1/compare", body, &r) == 0);
    CHECK(r.status == 200);
    cJSON *j = parse(&r);
    const cJSON *runs = cJSON_GetObjectItem(j, "runs");
    static const char *const names[2] = {"exact", "approximate"};
    double xy[2][2] = {{NAN, NAN}, {NAN, NAN}};
    for (int m = 0; m < 2; m++) {
        const cJSON *series = cJSON_GetObjectItem(cJSON_GetObjectItem(runs, names[m]), "series");
        if (!series)
            continue;
        const cJSON *x = cJSON_GetObjectItem(series, "x"), *y = cJSON_GetObjectItem(series, "y");
        int n = cJSON_GetArraySize(x);
        xy[m][0] = cJSON_GetArrayItem(x, n - 1)->valuedouble;
        xy[m][1] = cJSON_GetArrayItem(y, n - 1)->valuedouble;
    }
    cJSON_Delete(j);
    http_reply_free(&r);
    return hypot(xy[1][0] - xy[0][0], xy[1][1] - xy[0][1]);
}

static void test_cells_and_coincidence(int port)
{
    const char *sw = "{\"base\":" BASE ",\"parameters\":[{\"path\":\"/torques/values/0\",\"values\":[-0.1,0.02,0.1]},"
                     "{\"path\":\"/torques/values/3\",\"values\":[0.2,-0.07]}],\"metric\":\"final_position\"}";
    http_reply r;
    CHECK(http_post_json(port, "/api/v1/sweep", sw, &r) == 0);
    CHECK(r.status == 200);
    cJSON *j = parse(&r);
    const cJSON *grid = cJSON_GetObjectItem(cJSON_GetObjectItem(j, "grid"), "approximate");
    const cJSON *axes = cJSON_GetObjectItem(j, "axes");
    CHECK(cJSON_GetArraySize(grid) == 3 && strcmp(str(j, "reference"), "exact") == 0);
    for (int a = 0; a < 3; a++)
        for (int b = 0; b < 2; b++) {
            double m0 = cJSON_GetArrayItem(cJSON_GetArrayItem(axes, 0), a)->valuedouble;
            double m3 = cJSON_GetArrayItem(cJSON_GetArrayItem(axes, 1), b)->valuedouble;
            double cell = cJSON_GetArrayItem(cJSON_GetArrayItem(grid, a), b)->valuedouble;
            /* the same simulations; the JSON numbers round-trip, so only
             * hypot's last bit could differ */
            double direct = final_divergence_by_compare(port, m0, m3);
            CHECK_NEAR(cell, direct, 1e-14 * fmax(1, direct));
            CHECK(cell > 1e-3); /* these scenarios do diverge */
        }
    cJSON_Delete(j);
    http_reply_free(&r);

    CHECK(http_post_json(port, "/api/v1/sweep", DIAG, &r) == 0);
    CHECK(r.status == 200);
    j = parse(&r);
    grid = cJSON_GetObjectItem(cJSON_GetObjectItem(j, "grid"), "approximate");
    double on = 0, off = INFINITY;
    for (int a = 0; a < 3; a++)
        for (int b = 0; b < 3; b++) {
            double v = cJSON_GetArrayItem(cJSON_GetArrayItem(grid, a), b)->valuedouble;
            if (a == b)
                on = fmax(on, v);
            else
                off = fmin(off, v);
        }
    printf("# coincidence line over HTTP: on it %.3g m, least off it %.3g m\n", on, off);
    CHECK(on < 1e-8);  /* rtol 1e-10 over 3 s and ~1 m of travel */
    CHECK(off > 1e-3);
    cJSON_Delete(j);
    http_reply_free(&r);
}

static void test_job_lifecycle(int port)
{
    /* the same sweep as a job: 202, Location, and the identical grid */
    char loc[128], st[32];
    CHECK(start_job(port, DIAG, loc, sizeof loc) == 0);
    CHECK(strncmp(loc, "/api/v1/jobs/", 13) == 0);
    CHECK(wait_status(port, loc, "done") == 0);
    char rpath[160];
    snprintf(rpath, sizeof rpath, "%s/result", loc);
    http_reply a, b;
    CHECK(http_request(port, "GET", rpath, NULL, NULL, &a) == 0 && a.status == 200);
    CHECK(http_post_json(port, "/api/v1/sweep", DIAG, &b) == 0 && b.status == 200);
    CHECK(a.len == b.len && memcmp(a.body, b.body, a.len) == 0);
    http_reply_free(&a);
    http_reply_free(&b);
    expect_reply(port, "POST", loc, "{}", NULL, 405, "method_not_allowed");
    expect_reply(port, "DELETE", rpath, NULL, NULL, 405, "method_not_allowed");
    expect_reply(port, "DELETE", loc, NULL, NULL, 204, NULL); /* finished: forgotten */
    expect_reply(port, "GET", loc, NULL, NULL, 404, "not_found");
    expect_reply(port, "GET", rpath, NULL, NULL, 404, "not_found");
    expect_reply(port, "GET", "/api/v1/jobs/nothex", NULL, NULL, 404, "not_found");
    expect_reply(port, "GET", "/api/v1/jobs/0123456789abcdef0123456789abcdef", NULL, NULL, 404, "not_found");

    /* a big one: progress only grows; a single compare is served meanwhile */
    CHECK(start_job(port, BIG, loc, sizeof loc) == 0);
    snprintf(rpath, sizeof rpath, "%s/result", loc);
    double last = -1, p = 0;
    int polls = 0;
    while (job_state(port, loc, st, sizeof st, &p, NULL) == 200 && strcmp(st, "done") != 0 && polls < 6000) {
        CHECK(p >= last && p >= 0 && p <= 1);
        last = p;
        if (polls == 5) /* running: its result is not there yet */
            expect_reply(port, "GET", rpath, NULL, NULL, 409, "not_finished");
        polls++;
        usleep(5000);
    }
    CHECK(strcmp(st, "done") == 0 && p == 1);
    CHECK(polls > 5); /* we really saw it run */
    http_reply r;
    CHECK(http_request(port, "GET", rpath, NULL, NULL, &r) == 0 && r.status == 200);
    cJSON *j = parse(&r);
    const cJSON *grid = cJSON_GetObjectItem(cJSON_GetObjectItem(j, "grid"), "approximate");
    CHECK(cJSON_GetArraySize(grid) == 40 && cJSON_GetArraySize(cJSON_GetArrayItem(grid, 39)) == 40);
    cJSON_Delete(j);
    http_reply_free(&r);
}

/* Polls jobs 1 and 2 until job 1 has done at least min1 points and job 2
 * min2 (bounded: 10 s); out: job 1's count, job 2's, job 1's again. */
static void read_pair_until(int port, const char *loc1, const char *loc2, double min1, double min2, double *d1,
                            double *d2, double *d1b)
{
    char st[32];
    double p;
    for (int i = 0; i < 2000; i++) {
        job_state(port, loc1, st, sizeof st, &p, d1);
        job_state(port, loc2, st, sizeof st, &p, d2);
        job_state(port, loc1, st, sizeof st, &p, d1b);
        if (*d1 >= min1 && *d2 >= min2)
            return;
        usleep(5000);
    }
}

/* Only the submitter, or a request with the job's token (given once, in
 * the 202), may DELETE a job: an id travels in links and logs. */
static void test_delete_rights(int port)
{
    http_reply r;
    CHECK(http_request(port, "POST", "/api/v1/sweep", DIAG,
                       (const char *const[]){"Prefer: respond-async", "Content-Type: application/json", NULL}, &r) == 0);
    CHECK(r.status == 202);
    cJSON *j = cJSON_Parse(r.body);
    const cJSON *id = cJSON_GetObjectItemCaseSensitive(j, "id"), *tok = cJSON_GetObjectItemCaseSensitive(j, "token");
    CHECK(cJSON_IsString(id) && cJSON_IsString(tok) && strlen(tok->valuestring) == 32);
    char path[96], header[96], wrong[96], reply[4096];
    snprintf(path, sizeof path, "/api/v1/jobs/%s", cJSON_IsString(id) ? id->valuestring : "");
    snprintf(header, sizeof header, "X-Job-Token: %s\r\n", cJSON_IsString(tok) ? tok->valuestring : "");
    snprintf(wrong, sizeof wrong, "X-Job-Token: %s\r\n", cJSON_IsString(id) ? id->valuestring : "");
    CHECK(raw_request_from("127.0.0.2", port, "DELETE", path, NULL, reply, sizeof reply) == 403);
    CHECK(strstr(reply, "\"forbidden\"") != NULL);
    CHECK(raw_request_from("127.0.0.2", port, "DELETE", path, wrong, reply, sizeof reply) == 403);
    CHECK(raw_request_from("127.0.0.2", port, "GET", path, NULL, reply, sizeof reply) == 200); /* reading stays open */
    CHECK(!strstr(reply, "token")); /* given out once */
    const int st = raw_request_from("127.0.0.2", port, "DELETE", path, header, reply, sizeof reply);
    CHECK(st == 200 || st == 204);
    cJSON_Delete(j);
    http_reply_free(&r);
}

static void test_fairness_and_cancel(int port)
{
    char loc1[128], loc2[128], st[32];
    CHECK(start_job(port, BIG, loc1, sizeof loc1) == 0);
    CHECK(start_job(port, BIG, loc2, sizeof loc2) == 0);
    /* Both are "queued" until the dispatcher hands out their first points,
     * which on a loaded machine (CI runs the browser tests alongside) can
     * come after a compare's reply: wait for both to run first. */
    CHECK(wait_status(port, loc1, "running") == 0 && wait_status(port, loc2, "running") == 0);
    /* a single request is answered while both sweeps run */
    http_reply r;
    CHECK(http_post_json(port, "/api/v1/compare", BASE, &r) == 0);
    CHECK(r.status == 200);
    http_reply_free(&r);
    double p1, p2, d1, d2;
    CHECK(job_state(port, loc1, st, sizeof st, &p1, &d1) == 200);
    CHECK(strcmp(st, "running") == 0 && p1 < 1);
    /* Both progress together: neither waits for the other to finish.  The
     * first may have had a head start (the second's decoding runs on a
     * worker first, slower on a loaded machine), so shares are compared
     * over a window in which both ran, from b to e.  Each pair of readings
     * is job 1, job 2, job 1 again: job 1's count when job 2's was read
     * lies between its two readings, however long this thread stalled. */
    double b1, b2, b1b, e1, e2, e1b;
    read_pair_until(port, loc1, loc2, 20, 20, &b1, &b2, &b1b);
    read_pair_until(port, loc1, loc2, b1b + 100, b2 + 100, &e1, &e2, &e1b);
    job_state(port, loc1, st, sizeof st, &p1, &d1);
    job_state(port, loc2, st, sizeof st, &p2, &d2);
    printf("# two sweeps at once, over a window: %.0f to %.0f-%.0f and %.0f to %.0f points done\n", b1, e1, e1b, b2,
           e2);
    CHECK(e1 >= b1b + 100 && e2 >= b2 + 100 && p1 < 1 && p2 < 1);
    const double lo1 = e1 - b1b, hi1 = e1b - b1; /* job 1's points in job 2's window */
    CHECK(e2 - b2 > 0.75 * lo1 && e2 - b2 < 1.25 * hi1); /* shared about equally */

    /* DELETE a running job: cancelled, points stop, workers freed */
    http_reply dr;
    CHECK(http_request(port, "DELETE", loc1, NULL, NULL, &dr) == 0 && dr.status == 200);
    cJSON *j = parse(&dr);
    CHECK(strcmp(str(j, "status"), "cancelled") == 0);
    cJSON_Delete(j);
    http_reply_free(&dr);
    CHECK(http_request(port, "DELETE", loc2, NULL, NULL, &dr) == 0 && dr.status == 200);
    http_reply_free(&dr);
    int idle = 0;
    for (int i = 0; i < 1000 && !idle; i++) {
        idle = http_metric(port, "mecanum_sweeps_active") == 0 && http_metric(port, "mecanum_workers_busy") == 0;
        if (!idle)
            usleep(10000);
    }
    CHECK(idle);
    double before, after;
    CHECK(job_state(port, loc1, st, sizeof st, &p1, &before) == 200 && strcmp(st, "cancelled") == 0);
    usleep(100000);
    CHECK(job_state(port, loc1, st, sizeof st, &p1, &after) == 200 && after == before && p1 < 1);
    char rpath[160];
    snprintf(rpath, sizeof rpath, "%s/result", loc1);
    expect_reply(port, "GET", rpath, NULL, NULL, 409, "cancelled");
    expect_reply(port, "DELETE", loc1, NULL, NULL, 204, NULL);
    expect_reply(port, "DELETE", loc2, NULL, NULL, 204, NULL);
}

static void test_bad_sweeps(int port)
{
    const char *const J[] = {"Content-Type: application/json", NULL};
    expect_reply(port, "POST", "/api/v1/sweep", "{", J, 400, "invalid_json");
    expect_reply(port, "POST", "/api/v1/sweep", "{\"parameters\":[]}", J, 422, "missing_field");
    expect_reply(port, "POST", "/api/v1/sweep", "{\"base\":" BASE ",\"parameters\":[]}", J, 422, "invalid_value");
    expect_reply(port, "POST", "/api/v1/sweep",
           "{\"base\":" BASE ",\"parameters\":[{\"path\":\"/torques/values/9\",\"values\":[1]}]}", J, 422,
           "invalid_value");
    expect_reply(port, "POST", "/api/v1/sweep",
           "{\"base\":" BASE ",\"parameters\":[{\"path\":\"/t_end\",\"values\":[1e999]}]}", J, 422, "invalid_value");
    expect_reply(port, "POST", "/api/v1/sweep",
           "{\"base\":" BASE ",\"parameters\":[{\"path\":\"/t_end\",\"values\":[-1]}]}", J, 422, "invalid_value");
    expect_reply(port, "GET", "/api/v1/sweep", NULL, NULL, 405, "method_not_allowed");
    /* more points than --max-sweep-points 2000 */
    expect_reply(port, "POST", "/api/v1/sweep",
           "{\"base\":" BASE ",\"parameters\":[{\"path\":\"/t_end\",\"from\":1,\"to\":2,\"steps\":100},"
           "{\"path\":\"/samples\",\"from\":2,\"to\":100,\"steps\":99}]}", J, 422, "limit_exceeded");
}

/* Polls /metrics until no sweep is queued or running. */
static int wait_no_sweeps(int port)
{
    for (int i = 0; i < 6000; i++) {
        if (http_metric(port, "mecanum_sweeps_active") == 0)
            return 0;
        usleep(10000);
    }
    return -1;
}

/* Limits of jobs kept and sweeps at once, expiry and deadlines.  Each
 * step waits on the job's state or /metrics, so a slow (sanitizer,
 * loaded) machine changes how long it takes, not what it checks. */
static void test_limits(void)
{
    test_server s;
    const char *args[] = {"--workers", "1", "--max-jobs", "1", "--max-sweeps", "1", "--job-ttl", "1", "--quiet", NULL};
    CHECK(server_spawn(&s, binary, args) == 0);
    char loc[128], loc2[128], st[32];
    CHECK(start_job(s.port, LONGER_SWEEP, loc, sizeof loc) == 0);
    /* one sweep at once, one job kept: both kinds refused while it runs
     * (its deadline is the default 1800 s: it runs until cancelled) */
    const char *const J[] = {"Content-Type: application/json", NULL};
    expect_reply(s.port, "POST", "/api/v1/sweep", DIAG, J, 503, "too_many_sweeps");
    expect_reply(s.port, "POST", "/api/v1/sweep", DIAG, ASYNC, 503, "too_many_sweeps");
    expect_reply(s.port, "DELETE", loc, NULL, NULL, 200, NULL);
    CHECK(wait_no_sweeps(s.port) == 0);
    /* a finished job does not hold new work back: with --max-jobs 1 a new
     * job is taken and the finished one is forgotten to make room */
    CHECK(start_job(s.port, DIAG, loc2, sizeof loc2) == 0);
    CHECK(job_state(s.port, loc, st, sizeof st, NULL, NULL) == 404);
    CHECK(wait_status(s.port, loc2, "done") == 0);
    /* and a kept result expires after --job-ttl 1 s */
    int gone = 0;
    for (int i = 0; i < 500 && !gone; i++) {
        gone = job_state(s.port, loc2, st, sizeof st, NULL, NULL) == 404;
        if (!gone)
            usleep(10000);
    }
    CHECK(gone);
    CHECK(server_terminate(&s) == 0);

    /* the job's own deadline (1 s for ~16 s of work) fails it */
    const char *args1[] = {"--workers", "1", "--job-deadline", "1", "--quiet", NULL};
    CHECK(server_spawn(&s, binary, args1) == 0);
    CHECK(start_job(s.port, LONGER_SWEEP, loc, sizeof loc) == 0);
    CHECK(wait_status(s.port, loc, "failed") == 0);
    http_reply r;
    CHECK(http_request(s.port, "GET", loc, NULL, NULL, &r) == 0);
    cJSON *j = parse(&r);
    CHECK(strcmp(str(cJSON_GetObjectItem(j, "error"), "code"), "deadline_exceeded") == 0);
    cJSON_Delete(j);
    http_reply_free(&r);
    CHECK(server_terminate(&s) == 0);

    /* a synchronous sweep is bounded by --deadline */
    const char *args2[] = {"--workers", "2", "--deadline", "0.3", "--quiet", NULL};
    CHECK(server_spawn(&s, binary, args2) == 0);
    expect_reply(s.port, "POST", "/api/v1/sweep", SLOW_SWEEP, J, 504, "deadline_exceeded");
    CHECK(server_terminate(&s) == 0);
}

typedef struct bg_post {
    int port;
    long status;
    char code[64];
} bg_post;

static void *post_slow_sync(void *arg)
{
    bg_post *b = arg;
    http_reply r;
    if (http_post_json(b->port, "/api/v1/sweep", SLOW_SWEEP, &r) == 0) {
        b->status = r.status;
        http_error_code(&r, b->code, sizeof b->code);
        http_reply_free(&r);
    }
    return NULL;
}

static void test_shutdown(void)
{
    test_server s;
    /* a long deadline: the synchronous sweep must be running, not refused
     * as too slow for 30 s on a loaded machine */
    const char *args[] = {"--workers", "2", "--grace", "20", "--deadline", "600", "--quiet", NULL};
    CHECK(server_spawn(&s, binary, args) == 0);
    char loc[128];
    CHECK(start_job(s.port, SLOW_SWEEP, loc, sizeof loc) == 0);
    bg_post b = {.port = s.port};
    pthread_t t;
    pthread_create(&t, NULL, post_slow_sync, &b);
    int both = 0;
    for (int i = 0; i < 6000 && !both; i++) { /* the decode waits behind a ~1 s point */
        both = http_metric(s.port, "mecanum_sweeps_active") == 2;
        if (!both)
            usleep(10000);
    }
    CHECK(both);
    CHECK(server_terminate(&s) == 0); /* sweeps are cancelled, not waited for */
    pthread_join(t, NULL);
    CHECK(b.status == 503 && strcmp(b.code, "shutting_down") == 0);
}

int main(int argc, char **argv)
{
    if (argc < 2) {
        fprintf(stderr, "usage: test_sweeps SERVER_BINARY\n");
        return 2;
    }
    binary = argv[1];
    curl_global_init(CURL_GLOBAL_ALL);
    test_server s;
    const char *args[] = {"--workers", "2", "--max-sweep-points", "2000", "--quiet", NULL};
    CHECK(server_spawn(&s, binary, args) == 0);
    test_cells_and_coincidence(s.port);
    test_job_lifecycle(s.port);
    test_delete_rights(s.port);
    test_fairness_and_cancel(s.port);
    test_bad_sweeps(s.port);
    CHECK(server_terminate(&s) == 0);
    test_limits();
    test_shutdown();
    curl_global_cleanup();
    return check_summary("test_sweeps");
}
