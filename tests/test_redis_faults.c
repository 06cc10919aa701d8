/*
 * test_redis_faults.c - Redis jobs under faults and many clients (issue 23,
 * defects 9-13), over a real redis-server (redis_harness.c) and real
 * mecanum-server processes, each case failing on the code before the fix:
 *
 *   - eviction is per client: 200 jobs from one address never remove the
 *     results of five others (--max-jobs 16);
 *   - every key of a job expires (cells:<id> and seen:<id> had none);
 *   - a tampered cell fails its job with a reason instead of reaching the
 *     client as a result;
 *   - after a Redis restart the first job request is answered, not 503;
 *   - a submission cut by a paused, then by a killed Redis leaves no half
 *     job and no client slot held;
 *   - libmicrohttpd's thread does not wait while a worker submits a
 *     10000-point job (/healthz's worst latency against the submission's);
 *   - a graceful stop hands its points back at once, without counting a
 *     delivery: every replica restarted in turn during a 10000-point job,
 *     which still finishes whole;
 *   - AUTH with an ACL user and a password holding '/' and '%', from a file
 *     or percent-encoded in the URL; a wrong one never connects.
 * Every wait is a bounded poll of /metrics, of a job's status or of Redis.
 */
#define _GNU_SOURCE
#include <fcntl.h>
#include <pthread.h>
#include <stdatomic.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cjson/cJSON.h>
#include <curl/curl.h>

#include "check.h"
#include "http_client.h"
#include "redis_harness.h"
#include "sanitizer.h"

static const char *binary;
static char redis_arg[64];

/* one point of a few ms */
#define TQ "\"torques\":{\"type\":\"constant\",\"values\":[0.1,0.2,-0.1,0.05]}"
#define TINY "{\"base\":{\"t_end\":0.2,\"samples\":3," TQ "},\"parameters\":[{\"path\":\"/initial/omega\",\"values\":[0.5]}]}"
/* 10000 points of about a millisecond each */
#define BIG "{\"base\":{\"t_end\":0.2,\"samples\":3," TQ "},\"parameters\":[" \
            "{\"path\":\"/initial/omega\",\"from\":0,\"to\":1,\"steps\":100}," \
            "{\"path\":\"/torques/values/0\",\"from\":-0.1,\"to\":0.1,\"steps\":100}]}"

/* A replica on redis_arg with args (NULL-terminated) after its own; 0
 * once its dispatcher is connected. */
static int spawn_with(test_server *s, const char *url, const char *const *args)
{
    const char *all[32] = {"--workers", "1", "--redis", url, "--quiet"};
    int n = 5;
    for (int i = 0; args && args[i] && n < 31; i++)
        all[n++] = args[i];
    all[n] = NULL;
    if (server_spawn(s, binary, all) != 0)
        return -1;
    return http_metric_await_at_least(s->port, "mecanum_redis_up{conn=\"dispatcher\"}", 1, 30) == 1 ? 0 : -1;
}

/* DELETE of job id from source address src (its submitter): the status. */
static int delete_from(const char *src, int port, const char *id)
{
    char path[96], reply[4096];
    snprintf(path, sizeof path, "/api/v1/jobs/%s", id);
    return raw_request_from(src, port, "DELETE", path, NULL, reply, sizeof reply);
}

static int delete_job(int port, const char *id)
{
    char path[96];
    snprintf(path, sizeof path, "/api/v1/jobs/%s", id);
    http_reply r;
    if (http_request(port, "DELETE", path, NULL, NULL, &r) != 0)
        return 0;
    const int status = (int)r.status;
    http_reply_free(&r);
    return status;
}

/* ---- Redis's answers (RESP) ---- */

/* The bulk strings of a reply, arrays flattened ("*n\r\n$len\r\nstr\r\n:5\r\n
 * ..."), each NUL-terminated in place ("" for a nil), into out (cap of
 * them); integers and array heads are stepped over.  Their count. */
static size_t resp_strings(char *reply, char **out, size_t cap)
{
    static char nil[] = "";
    size_t n = 0;
    char *p = reply;
    while (*p && n < cap) {
        if (*p != '$') { /* '*', ':', '+': to the next line */
            p = strstr(p, "\r\n");
            if (!p)
                break;
            p += 2;
            continue;
        }
        const long len = strtol(p + 1, &p, 10);
        if (strncmp(p, "\r\n", 2) != 0)
            break;
        if (len < 0) {
            out[n++] = nil;
            p += 2;
            continue;
        }
        out[n++] = p + 2;
        p[2 + len] = '\0';
        p += 2 + len + 2;
    }
    return n;
}

/* The calls of a Redis command so far (INFO commandstats), or -1. */
static long command_calls(const char *cmd)
{
    static char buf[65536];
    char want[64];
    snprintf(want, sizeof want, "cmdstat_%s:calls=", cmd);
    if (redis_inline("INFO commandstats\r\n", buf, sizeof buf) <= 0)
        return -1;
    const char *p = strstr(buf, want);
    return p ? strtol(p + strlen(want), NULL, 10) : 0;
}

/* ---- the cases ---- */

/* Five clients' results survive 200 jobs from a sixth (--max-jobs 16): each
 * new job of the sixth forgets one of its own finished ones.  Before, the
 * finished job that ended first went, whoever's it was. */
static void test_per_client_eviction(char victims[5][64])
{
    test_server s;
    const char *args[] = {"--max-jobs", "16", "--client-sweeps", "4", NULL};
    CHECK(spawn_with(&s, redis_arg, args) == 0);
    char src[32], st[32], id[64];
    for (int v = 0; v < 5; v++) {
        snprintf(src, sizeof src, "127.0.0.%d", 2 + v);
        CHECK(submit_from(src, s.port, TINY, victims[v], 64) == 202);
        wait_ended(s.port, victims[v], st, sizeof st, 60);
        CHECK(strcmp(st, "done") == 0);
    }
    int accepted = 0, busy = 0;
    const double until = now_s() + 300;
    while (accepted < 200 && now_s() < until) {
        const int status = submit_from("127.0.0.9", s.port, TINY, id, sizeof id);
        accepted += status == 202;
        busy += status == 503; /* its 4 unfinished jobs: retried */
        if (status != 202)
            pause_ms(5);
    }
    CHECK(accepted == 200);
    int kept = 0;
    for (int v = 0; v < 5; v++) {
        char path[112], body[4096];
        snprintf(src, sizeof src, "127.0.0.%d", 2 + v);
        snprintf(path, sizeof path, "/api/v1/jobs/%s/result", victims[v]);
        kept += get_from(src, s.port, path, body, sizeof body) == 200;
    }
    printf("  200 jobs from one address (%d refusals at its cap of 4 unfinished): %d of 5 other clients' "
           "results kept\n", busy, kept);
    CHECK(kept == 5);
    CHECK(server_terminate(&s) == 0);
}

/* How many of Redis's keys have no expiry (TTL <= 0), said on stderr;
 * *keys and *cells: how many keys, and of them cells:<id>. */
static int keys_without_expiry(size_t *keys, int *cells)
{
    static char buf[1 << 20];
    char *names[4096];
    if (redis_inline("KEYS mecanum:*\r\n", buf, sizeof buf) <= 0)
        return -1;
    const size_t n = resp_strings(buf, names, 4096);
    int without = 0;
    *cells = 0;
    for (size_t i = 0; i < n; i++) {
        char cmd[160];
        snprintf(cmd, sizeof cmd, "TTL %s\r\n", names[i]);
        const long ttl = redis_int(cmd);
        *cells += strncmp(names[i], "mecanum:cells:", 14) == 0;
        if (ttl <= 0) {
            without++;
            fprintf(stderr, "  %s: TTL %ld\n", names[i], ttl);
        }
    }
    *keys = n;
    return without;
}

/* Every key has an expiry (TTL > 0), while a job runs and after the jobs:
 * before, cells:<id> and seen:<id> had none until their job ended, so a
 * job that never ended kept them for ever. */
static void test_every_key_expires(void)
{
    test_server s;
    CHECK(spawn_with(&s, redis_arg, NULL) == 0);
    char id[64], st[32];
    long done = 0;
    CHECK(submit(s.port, BIG, id, sizeof id) == 0);
    for (const double until = now_s() + 60; now_s() < until && done < 1; pause_ms(20))
        CHECK(job_status(s.port, id, st, sizeof st, &done) == 0);
    size_t n;
    int cells;
    const int running = keys_without_expiry(&n, &cells);
    printf("  %zu keys while a job runs (%d cells:<id>), %d without an expiry\n", n, cells, running);
    CHECK(done >= 1 && n > 0 && cells > 0 && running == 0);
    CHECK(delete_job(s.port, id) == 200);
    CHECK(server_terminate(&s) == 0);
    const int after = keys_without_expiry(&n, &cells);
    printf("  %zu keys after the jobs (%d cells:<id>), %d without an expiry\n", n, cells, after);
    CHECK(n > 0 && cells > 0 && after == 0);
}

/* A stored cell changed in Redis (to -1, which no metric is) fails the job
 * with the reason, for its status and its result; before, the result
 * carried the -1 as if computed. */
static void test_tampered_cell(void)
{
    test_server s;
    CHECK(spawn_with(&s, redis_arg, NULL) == 0);
    char id[64], st[32];
    CHECK(submit(s.port, TINY, id, sizeof id) == 0);
    wait_ended(s.port, id, st, sizeof st, 60);
    CHECK(strcmp(st, "done") == 0);
    char key[96], cmd[256], reply[64];
    snprintf(key, sizeof key, "mecanum:cells:%s", id);
    const double bad = -1.0;
    int n = snprintf(cmd, sizeof cmd, "*4\r\n$8\r\nSETRANGE\r\n$%zu\r\n%s\r\n$1\r\n0\r\n$8\r\n", strlen(key), key);
    memcpy(cmd + n, &bad, 8);
    memcpy(cmd + n + 8, "\r\n", 2);
    CHECK(redis_query(cmd, (size_t)n + 10, reply, sizeof reply) > 0 && reply[0] == ':');
    char path[112];
    snprintf(path, sizeof path, "/api/v1/jobs/%s/result", id);
    http_reply r;
    CHECK(http_request(s.port, "GET", path, NULL, NULL, &r) == 0 && r.status == 409);
    CHECK(r.body && strstr(r.body, "job_failed") && strstr(r.body, "changed"));
    http_reply_free(&r);
    snprintf(path, sizeof path, "/api/v1/jobs/%s", id);
    CHECK(http_request(s.port, "GET", path, NULL, NULL, &r) == 0 && r.status == 200);
    CHECK(r.body && strstr(r.body, "\"failed\"") && strstr(r.body, "corrupt_result"));
    http_reply_free(&r);
    CHECK(server_terminate(&s) == 0);
}

/* After Redis restarts, the first job request of a replica is answered
 * (its idle connections were closed by the old Redis: replaced at once),
 * not 503 queue_unavailable while redis_up still reads 1. */
static void test_reconnect_at_once(void)
{
    test_server s;
    CHECK(spawn_with(&s, redis_arg, NULL) == 0);
    char st[32], id[64];
    long done;
    CHECK(submit(s.port, TINY, id, sizeof id) == 0); /* the workers' connection is up */
    wait_ended(s.port, id, st, sizeof st, 60);       /* and the http one */
    CHECK(job_status(s.port, id, st, sizeof st, &done) == 0 && strcmp(st, "done") == 0);
    redis_stop();
    CHECK(redis_start() == 0);
    CHECK(http_metric(s.port, "mecanum_redis_up{conn=\"requests\"}") == 1); /* not noticed yet */
    char path[96];
    snprintf(path, sizeof path, "/api/v1/jobs/%s", id);
    http_reply r;
    CHECK(http_request(s.port, "GET", path, NULL, NULL, &r) == 0 && r.status == 200);
    http_reply_free(&r);
    CHECK(http_request(s.port, "POST", "/api/v1/sweep", TINY,
                       (const char *const[]){"Prefer: respond-async", "Content-Type: application/json", NULL},
                       &r) == 0 && r.status == 202);
    http_reply_free(&r);
    CHECK(server_terminate(&s) == 0);
}

/* A job's DELETE takes its submitter or its token (issue 23: anyone with
 * the id could delete it); reading it does not. */
static void test_delete_rights(void)
{
    test_server s;
    CHECK(spawn_with(&s, redis_arg, NULL) == 0);
    char req[1024], reply[4096];
    const int n = snprintf(req, sizeof req,
                           "POST /api/v1/sweep HTTP/1.1\r\nHost: x\r\nPrefer: respond-async\r\nContent-Type: "
                           "application/json\r\nConnection: close\r\nContent-Length: %zu\r\n\r\n%s", strlen(TINY), TINY);
    const int fd = raw_connect("127.0.0.40", s.port);
    CHECK(fd >= 0 && raw_send_all(fd, req, (size_t)n) == 0 && raw_read_reply(fd, 60, reply, sizeof reply) == 202);
    if (fd >= 0)
        close(fd);
    const char *b = strstr(reply, "\r\n\r\n");
    cJSON *j = b ? cJSON_Parse(b + 4) : NULL;
    const cJSON *id = cJSON_GetObjectItemCaseSensitive(j, "id"), *tok = cJSON_GetObjectItemCaseSensitive(j, "token");
    CHECK(cJSON_IsString(id) && cJSON_IsString(tok) && strlen(tok->valuestring) == 32);
    char path[96], header[96], wrong[96], st[32];
    snprintf(path, sizeof path, "/api/v1/jobs/%s", cJSON_IsString(id) ? id->valuestring : "");
    snprintf(header, sizeof header, "X-Job-Token: %s\r\n", cJSON_IsString(tok) ? tok->valuestring : "");
    snprintf(wrong, sizeof wrong, "X-Job-Token: %s\r\n", cJSON_IsString(id) ? id->valuestring : "");
    wait_ended(s.port, cJSON_IsString(id) ? id->valuestring : "", st, sizeof st, 60);
    CHECK(raw_request_from("127.0.0.41", s.port, "DELETE", path, NULL, reply, sizeof reply) == 403);
    CHECK(strstr(reply, "\"forbidden\"") != NULL);
    CHECK(raw_request_from("127.0.0.41", s.port, "DELETE", path, wrong, reply, sizeof reply) == 403);
    CHECK(raw_request_from("127.0.0.41", s.port, "GET", path, NULL, reply, sizeof reply) == 200);
    CHECK(!strstr(reply, "token")); /* given out once */
    CHECK(raw_request_from("127.0.0.41", s.port, "DELETE", path, header, reply, sizeof reply) == 204);
    CHECK(raw_request_from("127.0.0.40", s.port, "GET", path, NULL, reply, sizeof reply) == 404);
    cJSON_Delete(j);
    CHECK(server_terminate(&s) == 0);
}

/* ---- a submission cut short ---- */

typedef struct submission {
    int port;
    const char *src;
    int status;
    char id[64];
    double took_s;
} submission;

static void *submit_thread(void *arg)
{
    submission *b = arg;
    const double t0 = now_s();
    b->status = submit_from(b->src, b->port, BIG, b->id, sizeof b->id);
    b->took_s = now_s() - t0;
    return NULL;
}

/* Starts BIG's submission from src and returns once Redis has seen at least
 * 1000 of its XADDs but (unless the submission was quicker than the poll)
 * not its end: 1 then, 0 if the submission was over first (joined). */
static int submission_under_way(submission *b, pthread_t *t)
{
    const long base = command_calls("xadd");
    if (pthread_create(t, NULL, submit_thread, b) != 0)
        return 0;
    const double until = now_s() + 60;
    long calls = base;
    while (now_s() < until && calls < base + 1000 && calls >= 0)
        calls = command_calls("xadd");
    if (calls >= base + 1000 && calls < base + 10000)
        return 1;
    pthread_join(*t, NULL);
    if (b->status == 202)
        delete_from(b->src, b->port, b->id);
    return 0;
}

/* 1 if every queued job in Redis has all its points: in its stream, or done. */
static int no_half_job(void)
{
    static char keys[1 << 16];
    char *names[512];
    CHECK(redis_inline("KEYS mecanum:job:*\r\n", keys, sizeof keys) > 0);
    const size_t n = resp_strings(keys, names, 512);
    int whole = 1;
    for (size_t i = 0; i < n; i++) {
        char cmd[256], reply[256], *f[3];
        snprintf(cmd, sizeof cmd, "HMGET %s status points done\r\n", names[i]);
        if (redis_inline(cmd, reply, sizeof reply) <= 0 || resp_strings(reply, f, 3) != 3 || strcmp(f[0], "queued") != 0)
            continue;
        snprintf(cmd, sizeof cmd, "XLEN mecanum:points:%s\r\n", names[i] + strlen("mecanum:job:"));
        const long len = redis_int(cmd);
        if (len + atol(f[2]) != atol(f[1])) {
            fprintf(stderr, "  %s: queued with %ld of its %s points queued, %s done\n", names[i], len, f[1], f[2]);
            whole = 0;
        }
    }
    return whole;
}

/* Redis paused (SIGSTOP) in the middle of a 10000-point submission: the
 * client gets 503 and nothing of that job may hold its slot
 * (--client-sweeps 1) or stay queued half: the client's next job is taken
 * and runs.  Before, the job stayed queued with part of its points for
 * ever, and the next one was refused too_many_sweeps. */
static void test_paused_mid_submission(void)
{
    test_server s;
    const char *args[] = {"--client-sweeps", "1", NULL};
    CHECK(spawn_with(&s, redis_arg, args) == 0);
    submission b = {.port = s.port, .src = "127.0.0.20"};
    pthread_t t;
    int cut = 0;
    for (int tries = 0; tries < 5 && !cut; tries++)
        cut = submission_under_way(&b, &t);
    CHECK(cut);
    if (!cut) {
        server_terminate(&s);
        return;
    }
    kill(redis_pid, SIGSTOP);
    pthread_join(t, NULL); /* the replica's 1 s command timeout */
    kill(redis_pid, SIGCONT); /* Redis runs what was sent before the pause */
    printf("  Redis paused mid-submission: the client got %d after %.2f s\n", b.status, b.took_s);
    CHECK(b.status == 503);
    char id[64], st[32];
    int status = 0;
    for (const double until = now_s() + 30; now_s() < until; pause_ms(100)) {
        status = submit_from("127.0.0.20", s.port, TINY, id, sizeof id);
        if (status != 503 || strcmp(id, "queue_unavailable") != 0)
            break; /* a client retries this one (Retry-After): the connection comes back within 1 s */
    }
    if (status != 202)
        fprintf(stderr, "  the next job of the client: %d %s\n", status, id);
    CHECK(status == 202);
    wait_ended(s.port, id, st, sizeof st, 60);
    CHECK(strcmp(st, "done") == 0);
    CHECK(no_half_job());
    CHECK(redis_int("SCARD mecanum:client:127.0.0.20\r\n") <= 0);
    CHECK(server_terminate(&s) == 0);
}

/* Redis killed (kill -9, every write on disk: appendfsync always) in the
 * middle of a 10000-point submission and restarted from its AOF: no half
 * job, nothing in the client's set of unfinished jobs. */
static void test_killed_mid_submission(void)
{
    test_server s;
    CHECK(spawn_with(&s, redis_arg, NULL) == 0);
    CHECK(redis_ok("CONFIG SET appendfsync always\r\n"));
    submission b = {.port = s.port, .src = "127.0.0.21"};
    pthread_t t;
    int cut = 0;
    for (int tries = 0; tries < 5 && !cut; tries++)
        cut = submission_under_way(&b, &t);
    CHECK(cut);
    if (cut) {
        kill(redis_pid, SIGKILL);
        waitpid(redis_pid, NULL, 0);
        pthread_join(t, NULL);
        CHECK(redis_start() == 0); /* everysec again, from redis_start's arguments */
        printf("  Redis killed mid-submission and restarted: the client got %d\n", b.status);
        CHECK(b.status == 503);
        CHECK(no_half_job());
        CHECK(redis_int("SCARD mecanum:client:127.0.0.21\r\n") <= 0);
    }
    CHECK(server_terminate(&s) == 0);
}

/* ---- libmicrohttpd's thread and a large submission ---- */

typedef struct poller {
    int port;
    const char *path;
    atomic_int *stop;
    double worst_s;
    long n;
} poller;

static void *poll_thread(void *arg)
{
    poller *p = arg;
    while (!atomic_load(p->stop)) {
        http_reply r;
        const double t0 = now_s();
        if (http_request(p->port, "GET", p->path, NULL, NULL, &r) == 0)
            http_reply_free(&r);
        const double took = now_s() - t0;
        if (took > p->worst_s)
            p->worst_s = took;
        p->n++;
    }
    return NULL;
}

/* A worker submits 10000-point jobs while a client polls a job's status
 * and another /healthz.  The status is read on libmicrohttpd's thread:
 * behind the submission's lock (before), it held that thread, and
 * /healthz behind it, for the whole submission.  /healthz's worst must
 * stay well under the submission's time in Redis. */
static void test_healthz_during_submission(const char *id)
{
    test_server s;
    const char *args[] = {"--workers", "2", "--client-sweeps", "8", NULL};
    CHECK(spawn_with(&s, redis_arg, args) == 0);
    atomic_int stop = 0;
    char status_path[96];
    snprintf(status_path, sizeof status_path, "/api/v1/jobs/%s", id);
    poller status = {.port = s.port, .path = status_path, .stop = &stop};
    poller health = {.port = s.port, .path = "/healthz", .stop = &stop};
    pthread_t ts, th;
    CHECK(pthread_create(&ts, NULL, poll_thread, &status) == 0);
    CHECK(pthread_create(&th, NULL, poll_thread, &health) == 0);
    double slowest_submit = 0;
    for (int i = 0; i < 3; i++) {
        submission b = {.port = s.port, .src = "127.0.0.30"};
        submit_thread(&b);
        CHECK(b.status == 202);
        if (b.took_s > slowest_submit)
            slowest_submit = b.took_s;
        CHECK(delete_from(b.src, s.port, b.id) == 200);
    }
    atomic_store(&stop, 1);
    pthread_join(ts, NULL);
    pthread_join(th, NULL);
    system("uptime");
    printf("  3 submissions of 10000 points (slowest %.1f ms): /healthz worst %.1f ms of %ld, "
           "job status worst %.1f ms of %ld\n", 1e3 * slowest_submit, 1e3 * health.worst_s, health.n,
           1e3 * status.worst_s, status.n);
    CHECK(health.n > 0 && status.n > 0);
    CHECK(health.worst_s < 0.5 * slowest_submit);
    CHECK(server_terminate(&s) == 0);
}

/* ---- rolling restart ---- */

/* How many entries of job id's stream the consumers of process pid hold
 * (XPENDING's summary: [count, first, last, [[consumer, n]...]]). */
static long pending_of(const char *id, pid_t pid)
{
    static char buf[1 << 16];
    char cmd[160], tag[32];
    snprintf(cmd, sizeof cmd, "XPENDING mecanum:points:%s workers\r\n", id);
    snprintf(tag, sizeof tag, "-%d-", (int)pid);
    if (redis_inline(cmd, buf, sizeof buf) <= 0)
        return -1;
    char *f[256];
    const size_t n = resp_strings(buf, f, 256);
    long held = 0;
    for (size_t i = 0; i + 1 < n; i++)
        if (strstr(f[i], tag))
            held += atol(f[i + 1]);
    return held;
}

/* Every replica restarted in turn (SIGTERM, a new one started) during a
 * 10000-point job, twice over: each stop hands its points back at once,
 * as new entries (no delivery counted), so none of the stopped process's
 * stays pending for --redis-claim-after (15 s, the default, here) and the
 * job finishes whole, with no point_lost. */
static void test_rolling_restart(void)
{
    test_server rep[3];
    for (int i = 0; i < 3; i++)
        CHECK(spawn_with(&rep[i], redis_arg, NULL) == 0);
    char id[64], st[32];
    CHECK(submit(rep[0].port, BIG, id, sizeof id) == 0);
    const double t0 = now_s();
    long handed = 0, left = 0;
    int during = 0; /* stops while the job was unfinished (a fast machine may finish it first) */
    for (int round = 0; round < 6; round++) {
        test_server *r = &rep[round % 3];
        CHECK(http_metric_await_at_least(r->port, "mecanum_redis_points_computed_total", 1, 60) >= 1);
        const pid_t pid = r->pid;
        long done_now = 0;
        char now_st[32] = "";
        if (job_status(r->port, id, now_st, sizeof now_st, &done_now) == 0 && strcmp(now_st, "done") != 0)
            during++;
        CHECK(server_terminate(r) == 0);
        const long held = pending_of(id, pid);
        left += held > 0 ? held : 0;
        CHECK(held == 0);
        CHECK(spawn_with(r, redis_arg, NULL) == 0);
    }
    wait_ended(rep[1].port, id, st, sizeof st, 600);
    long done = 0;
    CHECK(job_status(rep[2].port, id, st, sizeof st, &done) == 0);
    printf("  6 graceful restarts (%d of them while the job ran) during a 10000-point job: %s after %.1f s, "
           "%ld points done, %ld left pending by a stopped replica\n", during, st, now_s() - t0, done, left);
    CHECK(during >= 1);
    CHECK(strcmp(st, "done") == 0 && done == 10000);
    char *res = result_of(rep[0].port, id);
    CHECK(res != NULL); /* every cell checked on the way */
    free(res);
    for (int i = 0; i < 3; i++)
        handed += http_metric(rep[i].port, "mecanum_redis_points_handed_back_total");
    (void)handed;
    for (int i = 0; i < 3; i++)
        CHECK(server_terminate(&rep[i]) == 0);
}

/* ---- AUTH ---- */

/* A second redis-server with an ACL user "app" whose password holds '/'
 * and '%', the default user off: the replica logs in from a password file
 * (the URL naming the user), or from the percent-encoded URL; a wrong
 * password never connects. */
static void test_auth(void)
{
    const int port = free_port();
    char ports[16], pwfile[96];
    snprintf(ports, sizeof ports, "%d", port);
    const pid_t pid = fork();
    if (pid == 0) {
        int null = open("/dev/null", O_WRONLY);
        dup2(null, 1);
        execlp("redis-server", "redis-server", "--port", ports, "--bind", "127.0.0.1", "--save", "", "--appendonly",
               "no", "--user", "default", "off", "--user", "app", "on", ">pa/ss%x", "~*", "&*", "+@all",
               (char *)NULL);
        _exit(127);
    }
    snprintf(pwfile, sizeof pwfile, "%s/redis-password", redis_dir);
    FILE *f = fopen(pwfile, "w");
    CHECK(f && fputs("pa/ss%x\n", f) >= 0);
    if (f)
        fclose(f);
    char url_user[96], url_pw[128], url_bad[128];
    snprintf(url_user, sizeof url_user, "redis://app:@127.0.0.1:%d", port);
    snprintf(url_pw, sizeof url_pw, "redis://app:pa%%2Fss%%25x@127.0.0.1:%d", port);
    snprintf(url_bad, sizeof url_bad, "redis://app:pa%%2Fss@127.0.0.1:%d", port);
    test_server a, b, c;
    const char *file_args[] = {"--redis-password-file", pwfile, NULL};
    CHECK(spawn_with(&a, url_user, file_args) == 0);
    CHECK(spawn_with(&b, url_pw, NULL) == 0);
    char id[64], st[32];
    CHECK(submit(a.port, TINY, id, sizeof id) == 0);
    wait_ended(b.port, id, st, sizeof st, 60);
    CHECK(strcmp(st, "done") == 0);
    const char *all[] = {"--workers", "1", "--redis", url_bad, "--quiet", NULL};
    CHECK(server_spawn(&c, binary, all) == 0);
    CHECK(http_metric_await_at_least(c.port, "mecanum_redis_up{conn=\"dispatcher\"}", 1, 3) == 0);
    CHECK(server_terminate(&a) == 0);
    CHECK(server_terminate(&b) == 0);
    CHECK(server_terminate(&c) == 0);
    kill(pid, SIGTERM);
    waitpid(pid, NULL, 0);
}

/* ---- a job's heavy points hold every worker (issue 23, item 3) ---- */

/* two points of ~1.3 s of solver work each, unloaded (a 1 kHz sine caps the
 * step), against a student's simulate of a few ms on another address */
#define HEAVY_POINTS "{\"base\":{\"t_end\":90,\"samples\":3,\"torques\":{\"type\":\"sine\"," \
    "\"amplitude\":[0.1,0.1,0.1,0.1],\"frequency\":[1000,1000,1000,1000]}}," \
    "\"parameters\":[{\"path\":\"/initial/omega\",\"values\":[0.5,0.6,0.7,0.8]}]}"
#define LIGHT_RUN "{" TQ ",\"t_end\":1,\"samples\":11}"

/* A light run takes milliseconds and a step chunk of a heavy point less;
 * without the yield the student waited for a point's end (over a second). */
#define STUDENT_LIMIT_S (TEST_UNDER_SANITIZER ? 1.0 : 0.5)

static void test_heavy_points_yield(void)
{
    enum { TRIES = 3 };
    test_server s;
    const char *more[] = {"--workers", "2", NULL}; /* after spawn_with's 1: the last one counts */
    CHECK(spawn_with(&s, redis_arg, more) == 0);
    char req[1024], reply[4096];
    const int n = snprintf(req, sizeof req,
                           "POST /api/v1/sweep HTTP/1.1\r\nHost: x\r\nPrefer: respond-async\r\nContent-Type: "
                           "application/json\r\nConnection: close\r\nContent-Length: %zu\r\n\r\n%s",
                           strlen(HEAVY_POINTS), HEAVY_POINTS);
    const int fd = raw_connect("127.0.0.50", s.port);
    CHECK(fd >= 0 && raw_send_all(fd, req, (size_t)n) == 0 && raw_read_reply(fd, 60, reply, sizeof reply) == 202);
    if (fd >= 0)
        close(fd);
    const char *b = strstr(reply, "\r\n\r\n");
    cJSON *j = b ? cJSON_Parse(b + 4) : NULL;
    const cJSON *id = cJSON_GetObjectItemCaseSensitive(j, "id");
    CHECK(cJSON_IsString(id));
    CHECK(http_metric_await_at_least(s.port, "mecanum_workers_busy", 2, 30) >= 2);
    double worst;
    const int served = raw_post_tries("127.0.0.51", s.port, "/api/v1/simulate", LIGHT_RUN, TRIES, STUDENT_LIMIT_S, 30,
                                      &worst);
    const long preempted = http_metric(s.port, "mecanum_pool_preemptions_total");
    const long busy = http_metric(s.port, "mecanum_workers_busy");
    printf("# heavy points: a job of 4 ~1.3 s points from 127.0.0.50 on 2 workers; student on 127.0.0.51 served "
           "%d of %d within %.1f s, slowest %.3f s; %ld preemptions, %ld workers busy\n",
           served, TRIES, STUDENT_LIMIT_S, worst, preempted, busy);
    CHECK(served == TRIES);
    CHECK(preempted >= TRIES);
    CHECK(busy == 2); /* the points still ran meanwhile: the student did not wait for their end */
    CHECK(delete_from("127.0.0.50", s.port, cJSON_IsString(id) ? id->valuestring : "") < 300);
    cJSON_Delete(j);
    CHECK(server_terminate(&s) == 0);
}

int main(int argc, char **argv)
{
    if (argc < 2) {
        fprintf(stderr, "usage: test_redis_faults SERVER_BINARY\n");
        return 2;
    }
    binary = argv[1];
    const int init = redis_harness_init("test_redis_faults");
    if (init != 0)
        return init;
    snprintf(redis_arg, sizeof redis_arg, "redis://127.0.0.1:%d", redis_port);
    curl_global_init(CURL_GLOBAL_ALL);
    const char *only = getenv("MECANUM_TEST_ONLY"); /* one case by name, when debugging */
#define RUN(name, call) if (!only || strcmp(only, name) == 0) call
    char victims[5][64] = {{0}};
    RUN("auth", test_auth());
    test_per_client_eviction(victims);
    RUN("expires", test_every_key_expires());
    RUN("reconnect", test_reconnect_at_once());
    RUN("tampered", test_tampered_cell());
    RUN("delete", test_delete_rights());
    RUN("paused", test_paused_mid_submission());
    RUN("killed", test_killed_mid_submission());
    RUN("healthz", test_healthz_during_submission(victims[0]));
    RUN("rolling", test_rolling_restart());
    RUN("heavy", test_heavy_points_yield());
    redis_harness_done();
    curl_global_cleanup();
    return check_summary("test_redis_faults");
}
