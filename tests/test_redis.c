/*
 * test_redis.c - sweep jobs shared by three mecanum-server processes
 * through one real redis-server (Debian's), which this test starts on a
 * free loopback port with AOF on and stops at the end.  Exits 77 (ctest:
 * skipped) when redis-server is not installed, or 1 (failed) if
 * MECANUM_REQUIRE_REDIS=1, as CI sets it.
 *
 * What must hold (issue 16): a job accepted by A is seen by B and C; each
 * replica computes a share (its own counter in /metrics); the result is the
 * synchronous sweep's, byte for byte; kill -9 of the accepting replica
 * mid-job still completes with the same result; a cancel sent to one
 * replica stops the points on all; caps hold across replicas; Redis stopped
 * mid-job and restarted: the job resumes (AOF), sweeps answer 503
 * queue_unavailable meanwhile and simulations 200; bad URLs are refused at
 * start.  Every other replica names Redis "localhost" instead of
 * 127.0.0.1 (the name lookup, redis_resolve.c).  Every wait is a bounded
 * poll of /metrics or the job's status.
 */
#define _GNU_SOURCE
#include <arpa/inet.h>
#include <errno.h>
#include <dirent.h>
#include <fcntl.h>
#include <netinet/in.h>
#include <pthread.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include <cjson/cJSON.h>
#include <curl/curl.h>

#include "check.h"
#include "gunzip.h"
#include "http_client.h"
#include "redis_harness.h"

static const char *binary;
static char redis_arg[64], redis_name_arg[64];

#define BASE "{\"models\":[\"exact\",\"approximate\"],\"torques\":{\"type\":\"constant\",\"values\":[0.05,0.25,-0.05,0.2]},\"t_end\":3,\"samples\":31}"
/* 900 points of a few ms: enough for three replicas to share */
#define SHARED "{\"base\":" BASE ",\"parameters\":[{\"path\":\"/torques/values/0\",\"from\":-0.2,\"to\":0.2,\"steps\":30}," \
               "{\"path\":\"/torques/values/3\",\"from\":-0.2,\"to\":0.2,\"steps\":30}]}"
/* 60 points of ~0.1 s (a 1 kHz sine caps the step): long enough to kill,
 * stop Redis or cancel in the middle */
#define SLOW "{\"base\":{\"t_end\":2,\"samples\":3,\"torques\":{\"type\":\"sine\",\"amplitude\":[0.1,0.1,0.1,0.1]," \
             "\"frequency\":[1000,1000,1000,1000]}},\"parameters\":[{\"path\":\"/initial/omega\",\"from\":0,\"to\":1,\"steps\":60}]}"
/* SLOW's points: 150 of them (the long job) and 12 (the short one) */
#define SLOW_BASE "{\"base\":{\"t_end\":2,\"samples\":3,\"torques\":{\"type\":\"sine\",\"amplitude\":[0.1,0.1,0.1,0.1]," \
                  "\"frequency\":[1000,1000,1000,1000]}},\"parameters\":[{\"path\":\"/initial/omega\",\"from\":0,\"to\":1,"
#define LONG_JOB SLOW_BASE "\"steps\":150}]}"
#define SHORT_JOB SLOW_BASE "\"steps\":12}]}"
/* one point of ~1 s of solver work */
#define ONE_SLOW "{\"base\":{\"t_end\":20,\"samples\":3,\"torques\":{\"type\":\"sine\",\"amplitude\":[0.1,0.1,0.1,0.1]," \
                 "\"frequency\":[1000,1000,1000,1000]}},\"parameters\":[{\"path\":\"/initial/omega\",\"values\":[0.5]}]}"
#define SIM "{\"torques\":{\"type\":\"constant\",\"values\":[0.1,0.1,0.1,0.1]},\"t_end\":1,\"samples\":11}"

static const char *const ASYNC[] = {"Prefer: respond-async", "Content-Type: application/json", NULL};

/* ---- replicas ---- */

/* Every other replica names Redis "localhost", so the lookup of a name
 * (server/jobs/redis/client/redis_resolve.c) is on the path too, not only numeric hosts.
 * Such a replica answers job requests 503 queue_unavailable until its
 * lookup has answered (it never waits for DNS on MHD's thread), so a
 * replica counts as started once its dispatcher is connected. */
static int spawn_replica(test_server *s, const char *client_sweeps)
{
    static int spawned;
    const char *url = spawned++ % 2 ? redis_name_arg : redis_arg;
    const char *args[] = {"--workers", "1", "--redis", url, "--redis-claim-after", "1",
                          "--client-sweeps", client_sweeps, "--quiet", NULL};
    if (server_spawn(s, binary, args) != 0)
        return -1;
    return http_metric_await_at_least(s->port, "mecanum_redis_up{conn=\"dispatcher\"}", 1, 30) == 1 ? 0 : -1;
}

static long metric(int port, const char *name)
{
    return http_metric(port, name);
}

/* Waits for the job to end, through port, and checks that it failed with
 * `reason` in its status. */
static void expect_failed(int port, const char *id, const char *reason)
{
    char st[32], path[96];
    wait_ended(port, id, st, sizeof st, 60);
    CHECK(strcmp(st, "failed") == 0);
    snprintf(path, sizeof path, "/api/v1/jobs/%s", id);
    http_reply r;
    CHECK(http_request(port, "GET", path, NULL, NULL, &r) == 0 && r.status == 200);
    CHECK(r.body && strstr(r.body, reason) != NULL);
    http_reply_free(&r);
}

static void check_same(const char *got, const char *want)
{
    CHECK(got && want && strcmp(got, want) == 0);
    if (got && want && strcmp(got, want) != 0)
        fprintf(stderr, "  result differs from the synchronous sweep:\n  %.200s\n  %.200s\n", got, want);
}

/* ---- the cases ---- */

/* How many of s's threads are named `name` (/proc/PID/task/N/comm). */
static int threads_named(const test_server *s, const char *name)
{
    char dir[64], path[64 + 256 + 8], comm[32];
    snprintf(dir, sizeof dir, "/proc/%d/task", (int)s->pid);
    DIR *d = opendir(dir);
    int n = 0;
    for (struct dirent *e; d && (e = readdir(d));) {
        snprintf(path, sizeof path, "%s/%s/comm", dir, e->d_name);
        FILE *f = e->d_name[0] != '.' ? fopen(path, "r") : NULL;
        if (f && fgets(comm, sizeof comm, f)) {
            comm[strcspn(comm, "\n")] = '\0';
            n += strcmp(comm, name) == 0;
        }
        if (f)
            fclose(f);
    }
    if (d)
        closedir(d);
    return n;
}

/* The dispatcher and the workers name themselves, so bench/redis.sh can
 * charge CPU time to each (and `top -H` tells them apart). */
static void test_thread_names(const test_server *s)
{
    static const char *const names[] = {"mecanum-redis", "mecanum-worker", "mecanum-sweeps"}; /* one each */
    for (int i = 0; i < 3; i++) { /* a thread names itself once it runs: wait for it (5 s at most) */
        for (int tries = 0; tries < 250 && threads_named(s, names[i]) != 1; tries++)
            pause_ms(20);
        CHECK(threads_named(s, names[i]) == 1);
    }
}

static void test_bad_url(void)
{
    const char *bad[] = {"http://127.0.0.1:6379", "redis://host:99999", "redis://:pw@/0", "redis://h/x"};
    for (size_t i = 0; i < sizeof bad / sizeof bad[0]; i++) {
        char log[128];
        snprintf(log, sizeof log, "%s/bad-url.log", redis_dir);
        pid_t pid = fork();
        if (pid == 0) {
            int fd = open(log, O_WRONLY | O_CREAT | O_TRUNC, 0600);
            dup2(fd, 2);
            execl(binary, binary, "--port", "0", "--redis", bad[i], (char *)NULL);
            _exit(127);
        }
        int status = 0;
        waitpid(pid, &status, 0);
        CHECK(WIFEXITED(status) && WEXITSTATUS(status) != 0 && WEXITSTATUS(status) != 127);
        FILE *f = fopen(log, "r");
        char text[512] = "";
        if (f) {
            size_t n = fread(text, 1, sizeof text - 1, f);
            text[n] = '\0';
            fclose(f);
        }
        CHECK(strstr(text, "not a Redis URL") != NULL);
    }
}

/* ~2 s on one worker here (the step cap, 2e6 steps, would end it near
 * t = 100 s): holds the worker while a result request waits */
#define BUSY_SIM "{\"t_end\":95,\"samples\":3,\"torques\":{\"type\":\"sine\",\"amplitude\":[0.1,0.1,0.1,0.1]," \
                 "\"frequency\":[1000,1000,1000,1000]}}"

static void *busy_simulate(void *arg)
{
    http_reply r;
    if (http_post_json(*(int *)arg, "/api/v1/simulate", BUSY_SIM, &r) == 0)
        http_reply_free(&r);
    return NULL;
}

/* A result is rebuilt on a worker, so its request waits like any other,
 * here behind a busy worker for several --rate-window periods: it must be
 * seen as waiting, not as a stalled upload (the rate rule dropped it once,
 * slow_upload), and its reply must keep the connection open for the next
 * request (a reply queued on resume in the headers' callback closed it). */
static void test_result_connection(const char *id, const char *want)
{
    test_server s;
    const char *args[] = {"--workers", "1", "--rate-window", "0.3", "--redis", redis_arg, "--quiet", NULL};
    CHECK(server_spawn(&s, binary, args) == 0);
    CHECK(http_metric_await_at_least(s.port, "mecanum_redis_up{conn=\"dispatcher\"}", 1, 30) == 1);
    pthread_t busy;
    CHECK(pthread_create(&busy, NULL, busy_simulate, &s.port) == 0);
    CHECK(http_metric_await_at_least(s.port, "mecanum_workers_busy", 1, 30) == 1);
    char req[192];
    const int n = snprintf(req, sizeof req, "GET /api/v1/jobs/%s/result HTTP/1.1\r\nHost: x\r\n\r\n", id);
    const size_t cap = (size_t)1 << 20;
    char *buf = malloc(cap);
    const int fd = raw_connect(NULL, s.port);
    CHECK(fd >= 0 && buf);
    for (int i = 0; i < 2 && fd >= 0 && buf; i++) { /* the same connection twice */
        CHECK(raw_send_all(fd, req, (size_t)n) == 0);
        CHECK(raw_read_reply(fd, 60, buf, cap) == 200);
        CHECK(strcasestr(buf, "\r\nConnection: close") == NULL);
        const char *body = strstr(buf, "\r\n\r\n");
        CHECK(body && want && strcmp(body + 4, want) == 0);
    }
    if (fd >= 0)
        close(fd);
    free(buf);
    pthread_join(busy, NULL);
    CHECK(metric(s.port, "mecanum_connections_closed_total{reason=\"slow_upload\"}") == 0);
    CHECK(server_terminate(&s) == 0);
}

static void test_shared(test_server *rep, const char *want)
{
    long before[3];
    for (int i = 0; i < 3; i++)
        before[i] = metric(rep[i].port, "mecanum_redis_points_computed_total");
    char id[64], st[32];
    long done;
    CHECK(submit(rep[0].port, SHARED, id, sizeof id) == 0);
    CHECK(job_status(rep[1].port, id, st, sizeof st, &done) == 0); /* any replica knows it */
    CHECK(job_status(rep[2].port, id, st, sizeof st, &done) == 0);
    wait_ended(rep[2].port, id, st, sizeof st, 120);
    CHECK(strcmp(st, "done") == 0);
    /* A replica counts its point after the script that wrote it (and ended
     * the job) answered: the status can say "done" a moment before the
     * last count moves, so wait (hang detector: 30 s) for the counts. */
    long total = 0, share[3] = {0};
    for (int tries = 0; tries < 3000 && total < 900; tries++) {
        if (tries)
            usleep(10000);
        total = 0;
        for (int i = 0; i < 3; i++)
            total += share[i] = metric(rep[i].port, "mecanum_redis_points_computed_total") - before[i];
    }
    for (int i = 0; i < 3; i++) {
        printf("  replica %d computed %ld of 900 points\n", i, share[i]);
        CHECK(share[i] > 0);
    }
    CHECK(total >= 900); /* at least once each */
    char path0[96];
    snprintf(path0, sizeof path0, "/api/v1/jobs/%s", id);
    http_reply e; /* every key now expires --job-ttl (600 s) after the end */
    CHECK(http_request(rep[0].port, "GET", path0, NULL, NULL, &e) == 0 && e.status == 200);
    cJSON *ej = cJSON_Parse(e.body);
    const cJSON *exp = cJSON_GetObjectItemCaseSensitive(ej, "expires_in_s");
    CHECK(cJSON_IsNumber(exp) && exp->valuedouble > 0 && exp->valuedouble <= 600);
    cJSON_Delete(ej);
    http_reply_free(&e);
    char *got = result_of(rep[1].port, id);
    check_same(got, want);
    free(got);
    /* gzip'd when asked (rebuilt and compressed on a worker of the replica
     * asked), decoding to the same bytes */
    char rpath[112];
    snprintf(rpath, sizeof rpath, "/api/v1/jobs/%s/result", id);
    static const char *const gz[] = {"Accept-Encoding: gzip", NULL};
    http_reply z;
    char enc[32] = "";
    CHECK(http_request(rep[2].port, "GET", rpath, NULL, gz, &z) == 0 && z.status == 200);
    CHECK(http_header(&z, "Content-Encoding", enc, sizeof enc) == 0 && strcmp(enc, "gzip") == 0);
    size_t zn = 0;
    char *unz = gunzip(z.body, z.len, &zn);
    CHECK(unz && want && zn == strlen(want) && z.len < zn);
    check_same(unz, want);
    free(unz);
    http_reply_free(&z);
    test_result_connection(id, want);
    char path[96];
    snprintf(path, sizeof path, "/api/v1/jobs/%s", id);
    http_reply r;
    CHECK(http_request(rep[2].port, "DELETE", path, NULL, NULL, &r) == 0 && r.status == 204);
    http_reply_free(&r);
    CHECK(http_request(rep[0].port, "GET", path, NULL, NULL, &r) == 0 && r.status == 404);
    http_reply_free(&r);
}

static void test_kill_accepting(test_server *rep, const char *want)
{
    const long a0 = metric(rep[0].port, "mecanum_redis_points_computed_total");
    const long claimed0 = metric(rep[1].port, "mecanum_redis_points_claimed_total") +
                          metric(rep[2].port, "mecanum_redis_points_claimed_total");
    char id[64], st[32];
    CHECK(submit(rep[0].port, SLOW, id, sizeof id) == 0);
    CHECK(http_metric_await_at_least(rep[0].port, "mecanum_redis_points_computed_total", a0 + 1, 30) > a0);
    kill_replica(&rep[0]); /* mid-job, holding points it had taken */
    wait_ended(rep[1].port, id, st, sizeof st, 90);
    CHECK(strcmp(st, "done") == 0);
    const long claimed = metric(rep[1].port, "mecanum_redis_points_claimed_total") +
                         metric(rep[2].port, "mecanum_redis_points_claimed_total") - claimed0;
    printf("  after kill -9: %ld points claimed from the dead replica\n", claimed);
    CHECK(claimed > 0);
    char *got = result_of(rep[2].port, id);
    check_same(got, want);
    free(got);
    CHECK(spawn_replica(&rep[0], "2") == 0);
}

static void test_cancel_and_caps(test_server *rep)
{
    char id1[64], id2[64], id3[64];
    CHECK(submit(rep[0].port, SLOW, id1, sizeof id1) == 0);
    CHECK(submit(rep[1].port, SLOW, id2, sizeof id2) == 0);
    http_reply r; /* --client-sweeps 2, counted across replicas */
    CHECK(http_request(rep[2].port, "POST", "/api/v1/sweep", SLOW, ASYNC, &r) == 0 && r.status == 503);
    char code[64];
    CHECK(strcmp(http_error_code(&r, code, sizeof code), "too_many_sweeps") == 0);
    http_reply_free(&r);
    (void)id3;
    long computed[3], ends[3];
    for (int i = 0; i < 3; i++) {
        computed[i] = metric(rep[i].port, "mecanum_redis_points_computed_total");
        ends[i] = metric(rep[i].port, "mecanum_redis_job_ends_seen_total");
    }
    for (int i = 0; i < 3; i++) /* every replica is working on the jobs */
        CHECK(http_metric_await_at_least(rep[i].port, "mecanum_redis_points_computed_total", computed[i] + 1, 30) > computed[i]);
    const double t0 = now_s();
    for (int j = 0; j < 2; j++) {
        char path[96];
        snprintf(path, sizeof path, "/api/v1/jobs/%s", j == 0 ? id1 : id2);
        CHECK(http_request(rep[2 - j].port, "DELETE", path, NULL, NULL, &r) == 0 && r.status == 200);
        http_reply_free(&r);
    }
    int stopped = 0;
    while (!stopped && now_s() < t0 + 10) {
        stopped = 1;
        for (int i = 0; i < 3; i++)
            stopped &= metric(rep[i].port, "mecanum_redis_job_ends_seen_total") > ends[i] &&
                        metric(rep[i].port, "mecanum_redis_points_running") == 0;
        if (!stopped)
            pause_ms(10);
    }
    CHECK(stopped);
    printf("  cancel sent to one replica: every replica saw it and had no point running after %.2f s\n",
           now_s() - t0);
    char st[32];
    long done;
    CHECK(job_status(rep[0].port, id1, st, sizeof st, &done) == 0 && strcmp(st, "cancelled") == 0);
    CHECK(done < 60);
    /* the cap is free again */
    CHECK(submit(rep[2].port, SLOW, id3, sizeof id3) == 0);
    char path[96];
    snprintf(path, sizeof path, "/api/v1/jobs/%s", id3);
    CHECK(http_request(rep[2].port, "DELETE", path, NULL, NULL, &r) == 0 && r.status == 200);
    http_reply_free(&r);
}

/* Jobs take turns on the replicas, whatever their order of submission: a
 * short job submitted behind a long one is done while the long one is far
 * from done.  Read in submission order, the short job's points would come
 * after all 150 of the long one's were taken (done >= 147 by then). */
static void test_jobs_take_turns(test_server *rep)
{
    char big[64], small[64], st[32];
    long done = 0;
    CHECK(submit(rep[0].port, LONG_JOB, big, sizeof big) == 0);
    for (const double until = now_s() + 30; now_s() < until && done < 3; pause_ms(20))
        CHECK(job_status(rep[0].port, big, st, sizeof st, &done) == 0);
    CHECK(done >= 3); /* under way, its unread points queued ahead of the next job's */
    const double t0 = now_s();
    CHECK(submit(rep[1].port, SHORT_JOB, small, sizeof small) == 0);
    wait_ended(rep[2].port, small, st, sizeof st, 60);
    CHECK(strcmp(st, "done") == 0);
    const double took = now_s() - t0;
    CHECK(job_status(rep[0].port, big, st, sizeof st, &done) == 0);
    printf("  a 12-point job submitted behind a 150-point one: done in %.2f s, when the long one had %ld of 150\n",
           took, done);
    CHECK(strcmp(st, "running") == 0 && done < 75);
    char path[96];
    snprintf(path, sizeof path, "/api/v1/jobs/%s", big);
    http_reply r;
    CHECK(http_request(rep[2].port, "DELETE", path, NULL, NULL, &r) == 0 && r.status == 200);
    http_reply_free(&r);
    char cmd[128]; /* a job's unread points go with it */
    snprintf(cmd, sizeof cmd, "EXISTS mecanum:points:%s\r\n", big);
    CHECK(redis_int(cmd) == 0);
}

static void test_redis_outage(test_server *rep, const char *want)
{
    char id[64], st[32], code[64], retry[16];
    long done = 0;
    CHECK(submit(rep[0].port, SLOW, id, sizeof id) == 0);
    const double until = now_s() + 30;
    while (now_s() < until && (job_status(rep[1].port, id, st, sizeof st, &done) != 0 || done == 0))
        pause_ms(20);
    CHECK(done > 0);
    redis_stop();
    http_reply r;
    char path[96];
    snprintf(path, sizeof path, "/api/v1/jobs/%s", id);
    CHECK(http_request(rep[1].port, "GET", path, NULL, NULL, &r) == 0 && r.status == 503);
    CHECK(strcmp(http_error_code(&r, code, sizeof code), "queue_unavailable") == 0);
    CHECK(http_header(&r, "Retry-After", retry, sizeof retry) == 0 && atoi(retry) > 0);
    http_reply_free(&r);
    CHECK(http_request(rep[2].port, "POST", "/api/v1/sweep", SLOW, ASYNC, &r) == 0 && r.status == 503);
    CHECK(strcmp(http_error_code(&r, code, sizeof code), "queue_unavailable") == 0);
    http_reply_free(&r);
    CHECK(http_post_json(rep[0].port, "/api/v1/simulate", SIM, &r) == 0 && r.status == 200);
    http_reply_free(&r);
    const char *up = "mecanum_redis_up{conn=\"dispatcher\"}";
    double t = now_s() + 10;
    while (now_s() < t && metric(rep[1].port, up) != 0)
        pause_ms(20);
    CHECK(metric(rep[1].port, up) == 0);
    CHECK(redis_start() == 0); /* same port and directory: the AOF comes back */
    wait_ended(rep[1].port, id, st, sizeof st, 120);
    CHECK(strcmp(st, "done") == 0);
    t = now_s() + 10;
    while (now_s() < t && metric(rep[1].port, up) != 1)
        pause_ms(20);
    CHECK(metric(rep[1].port, up) == 1);
    CHECK(metric(rep[1].port, "mecanum_redis_reconnects_total") > 0);
    char *got = result_of(rep[2].port, id);
    check_same(got, want);
    free(got);
}

/* A point whose replica dies every time it runs it: after
 * REDIS_MAX_DELIVERIES (3) deliveries the next replica to take it ends the
 * job failed, saying why, instead of computing it forever. */
static void test_point_lost(void)
{
    test_server x;
    char id[64];
    CHECK(spawn_replica(&x, "2") == 0);
    CHECK(submit(x.port, ONE_SLOW, id, sizeof id) == 0);
    for (int delivery = 1; delivery <= 3; delivery++) {
        const double until = now_s() + 30;
        while (now_s() < until && metric(x.port, "mecanum_redis_points_running") < 1)
            pause_ms(20);
        CHECK(metric(x.port, "mecanum_redis_points_running") == 1);
        kill_replica(&x); /* dies on the point, delivery after delivery */
        CHECK(spawn_replica(&x, "2") == 0);
    }
    expect_failed(x.port, id, "\"point_lost\"");
    expect_failed(x.port, id, "taken 4 times");
    CHECK(server_terminate(&x) == 0);
}

/* One point that fails (the step cap, after ~2 s of solving) when its
 * replica cannot record the job's end: the replica must keep the point and
 * end the job once Redis answers again, not acknowledge the point as if
 * the end had been recorded (which left the job "running" until its keys
 * expired).  To make "connected, but the end is lost" happen for sure,
 * Redis is stopped (SIGSTOP: connections still open, commands time out)
 * while the point finishes, then killed, so that the end the replica sent
 * is never executed, and restarted from its AOF (fsync on every write for
 * this test, so the job is on disk the moment it is submitted and Redis
 * can be stopped at once, well before the point ends).  The replica must have
 * reconnected twice after the point finished: so it has tried to settle
 * the point at least once in between.  One replica only, so no other can
 * take the point over and end the job in its stead. */
#define ONE_FAILING "{\"base\":{\"t_end\":200,\"samples\":3,\"torques\":{\"type\":\"sine\"," \
                    "\"amplitude\":[0.1,0.1,0.1,0.1],\"frequency\":[1000,1000,1000,1000]}}," \
                    "\"parameters\":[{\"path\":\"/initial/omega\",\"values\":[0.5]}]}"
static void test_end_lost_while_settling(void)
{
    test_server x;
    char id[64];
    CHECK(spawn_replica(&x, "2") == 0);
    CHECK(redis_ok("CONFIG SET appendfsync always\r\n")); /* until the restart below */
    CHECK(submit(x.port, ONE_FAILING, id, sizeof id) == 0);
    CHECK(http_metric_await_at_least(x.port, "mecanum_redis_points_running", 1, 30) == 1);
    kill(redis_pid, SIGSTOP);
    CHECK(http_metric_await_at_most(x.port, "mecanum_redis_points_running", 0, 60) == 0); /* 422 step_limit */
    const long r0 = metric(x.port, "mecanum_redis_reconnects_total");
    CHECK(http_metric_await_at_least(x.port, "mecanum_redis_reconnects_total", r0 + 2, 60) >= r0 + 2);
    kill(redis_pid, SIGKILL); /* what the replica sent since the stop is lost */
    waitpid(redis_pid, NULL, 0);
    CHECK(redis_start() == 0);
    expect_failed(x.port, id, "\"step_limit\"");
    CHECK(metric(x.port, "mecanum_redis_points_failed_total") == 1); /* counted once, not per try */
    CHECK(server_terminate(&x) == 0);
}

/* The job's wall-clock limit (--job-deadline) holds in Redis mode: it is
 * stored with the job by the replica that accepted it, and whichever
 * replica next looks at the job past that time ends it `failed` with
 * deadline_exceeded; no replica keeps computing its points after that.
 * SLOW is about 6 s of work on one worker against a 1 s limit. */
static void test_job_deadline(void)
{
    test_server a, b;
    const char *args[] = {"--workers", "1", "--redis", redis_arg, "--redis-claim-after", "1", "--job-deadline", "1",
                          "--quiet", NULL};
    CHECK(server_spawn(&a, binary, args) == 0);
    CHECK(server_spawn(&b, binary, args) == 0);
    char id[64], st[32];
    CHECK(submit(a.port, SLOW, id, sizeof id) == 0);
    expect_failed(b.port, id, "\"deadline_exceeded\""); /* through the other replica */
    long at_failure = -1;
    CHECK(job_status(a.port, id, st, sizeof st, &at_failure) == 0 && at_failure < 60);
    /* The points not yet read went with the job's stream: once nothing
     * runs, what came back is at most what the two replicas held when the
     * job failed (a window each: 1 worker + a batch of 4), on top of the
     * points done by then; with one stream for all jobs, the job's
     * unread points were still read and skipped, one by one (up to 60).
     * A point that finished after the failure is skipped, not counted. */
    CHECK(http_metric_await_at_most(a.port, "mecanum_redis_points_running", 0, 30) == 0);
    CHECK(http_metric_await_at_most(b.port, "mecanum_redis_points_running", 0, 30) == 0);
    long computed = 0, skipped = 0, failed = 0;
    const int ports[] = {a.port, b.port};
    for (int i = 0; i < 2; i++) {
        computed += metric(ports[i], "mecanum_redis_points_computed_total");
        skipped += metric(ports[i], "mecanum_redis_points_skipped_total");
        failed += metric(ports[i], "mecanum_redis_points_failed_total");
    }
    printf("  job past its deadline: %ld points done when it failed; in all %ld computed, %ld skipped, %ld failed\n",
           at_failure, computed, skipped, failed);
    CHECK(computed <= at_failure + 2 && failed <= 2);
    CHECK(computed + skipped + failed <= at_failure + 2 * 5);
    char cmd[128];
    snprintf(cmd, sizeof cmd, "EXISTS mecanum:points:%s\r\n", id);
    CHECK(redis_int(cmd) == 0);
    long final_done = -1;
    CHECK(job_status(b.port, id, st, sizeof st, &final_done) == 0 && final_done <= at_failure + 2);
    CHECK(server_terminate(&a) == 0);
    CHECK(server_terminate(&b) == 0);
}

int main(int argc, char **argv)
{
    if (argc < 2) {
        fprintf(stderr, "usage: test_redis SERVER_BINARY\n");
        return 2;
    }
    binary = argv[1];
    const int init = redis_harness_init("test_redis");
    if (init != 0)
        return init;
    snprintf(redis_arg, sizeof redis_arg, "redis://127.0.0.1:%d", redis_port);
    snprintf(redis_name_arg, sizeof redis_name_arg, "redis://localhost:%d", redis_port);
    curl_global_init(CURL_GLOBAL_ALL);
    test_bad_url();
    test_server ref, rep[3];
    const char *ref_args[] = {"--workers", "2", "--sweep-sync-points", "100000", "--deadline", "600", "--quiet", NULL};
    CHECK(server_spawn(&ref, binary, ref_args) == 0);
    char *want_shared = sync_reference(ref.port, SHARED), *want_slow = sync_reference(ref.port, SLOW);
    CHECK(want_shared && want_slow);
    CHECK(server_terminate(&ref) == 0);
    for (int i = 0; i < 3; i++)
        CHECK(spawn_replica(&rep[i], "2") == 0);
    test_thread_names(&rep[0]);
    test_shared(rep, want_shared);
    test_kill_accepting(rep, want_slow);
    test_cancel_and_caps(rep);
    test_jobs_take_turns(rep);
    test_redis_outage(rep, want_slow);
    for (int i = 0; i < 3; i++)
        CHECK(server_terminate(&rep[i]) == 0);
    test_point_lost();
    test_job_deadline();
    test_end_lost_while_settling();
    redis_harness_done();
    free(want_shared);
    free(want_slow);
    curl_global_cleanup();
    return check_summary("test_redis");
}
