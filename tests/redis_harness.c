/* redis_harness.c - see redis_harness.h. */
#define _GNU_SOURCE
#include "redis_harness.h"

#include <arpa/inet.h>
#include <fcntl.h>
#include <netinet/in.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/socket.h>
#include <sys/time.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include <cjson/cJSON.h>

char redis_dir[64];
int redis_port;
pid_t redis_pid;
const char *const *redis_extra_args;

static const char *const ASYNC[] = {"Prefer: respond-async", "Content-Type: application/json", NULL};

double now_s(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

void pause_ms(long ms) /* between polls of a bounded loop */
{
    struct timespec ts = {ms / 1000, (ms % 1000) * 1000000L};
    nanosleep(&ts, NULL);
}

/* ---- redis-server ---- */

int free_port(void)
{
    int fd = socket(AF_INET, SOCK_STREAM, 0);
    struct sockaddr_in a = {.sin_family = AF_INET, .sin_addr.s_addr = htonl(INADDR_LOOPBACK)};
    socklen_t n = sizeof a;
    int port = -1;
    if (fd >= 0 && bind(fd, (struct sockaddr *)&a, sizeof a) == 0 && getsockname(fd, (struct sockaddr *)&a, &n) == 0)
        port = ntohs(a.sin_port);
    if (fd >= 0)
        close(fd);
    return port;
}

ssize_t redis_query(const char *cmd, size_t n, char *buf, size_t cap)
{
    int fd = socket(AF_INET, SOCK_STREAM, 0);
    struct sockaddr_in a = {.sin_family = AF_INET, .sin_port = htons((uint16_t)redis_port),
                            .sin_addr.s_addr = htonl(INADDR_LOOPBACK)};
    static const char quit[] = "QUIT\r\n";
    const struct timeval limit = {.tv_sec = 10}; /* a stopped Redis: give up, do not hang */
    ssize_t got = -1;
    if (fd >= 0)
        setsockopt(fd, SOL_SOCKET, SO_RCVTIMEO, &limit, sizeof limit);
    if (fd >= 0 && connect(fd, (struct sockaddr *)&a, sizeof a) == 0 && write(fd, cmd, n) == (ssize_t)n &&
        write(fd, quit, sizeof quit - 1) == (ssize_t)(sizeof quit - 1)) {
        got = 0;
        for (ssize_t r; (size_t)got + 1 < cap && (r = read(fd, buf + got, cap - 1 - (size_t)got)) > 0;)
            got += r; /* to QUIT's close */
    }
    if (got >= 5 && strncmp(buf + got - 5, "+OK\r\n", 5) == 0)
        got -= 5;
    buf[got > 0 ? got : 0] = '\0';
    if (fd >= 0)
        close(fd);
    return got;
}

ssize_t redis_inline(const char *cmd, char *buf, size_t cap)
{
    return redis_query(cmd, strlen(cmd), buf, cap);
}

/* 1 if it answered +OK. */
int redis_ok(const char *cmd)
{
    char buf[64];
    return redis_inline(cmd, buf, sizeof buf) >= 3 && strncmp(buf, "+OK", 3) == 0;
}

/* Its integer answer (":n"); -1 for any other. */
long redis_int(const char *cmd)
{
    char buf[64];
    return redis_inline(cmd, buf, sizeof buf) >= 3 && buf[0] == ':' ? strtol(buf + 1, NULL, 10) : -1;
}

/* 1 if redis answers PING with +PONG. */
int redis_pong(void)
{
    char buf[16];
    return redis_inline("PING\r\n", buf, sizeof buf) >= 5 && strncmp(buf, "+PONG", 5) == 0;
}

int redis_start(void)
{
    char port[16];
    snprintf(port, sizeof port, "%d", redis_port);
    const char *argv[64] = {"redis-server", "--port", port, "--bind", "127.0.0.1", "--dir", redis_dir,
                            "--appendonly", "yes", "--appendfsync", "everysec", "--save", ""};
    int argc = 13;
    for (int i = 0; redis_extra_args && redis_extra_args[i] && argc < 63; i++)
        argv[argc++] = redis_extra_args[i];
    argv[argc] = NULL;
    redis_pid = fork();
    if (redis_pid == 0) {
        int null = open("/dev/null", O_WRONLY);
        dup2(null, 1);
        /* AOF for the restart tests; fsync once a second, not per write: a
         * disk slowed by a loaded CI machine must not break the replicas'
         * 1 s command timeout.  redis_stop's SIGTERM flushes the file. */
        execvp("redis-server", (char *const *)argv);
        _exit(127);
    }
    for (int i = 0; i < 500; i++) { /* up to 5 s */
        if (redis_pong())
            return 0;
        pause_ms(10);
    }
    return -1;
}

/* SIGTERM: Redis flushes the AOF and exits. */
void redis_stop(void)
{
    kill(redis_pid, SIGTERM);
    waitpid(redis_pid, NULL, 0);
}

static int have_redis_server(void)
{
    return system("command -v redis-server >/dev/null 2>&1") == 0;
}

int redis_harness_init(const char *test_name)
{
    if (!have_redis_server()) {
        /* CI sets MECANUM_REQUIRE_REDIS=1: there a skip would hide a set-up
         * that stopped installing redis-server, so it fails instead */
        const char *req = getenv("MECANUM_REQUIRE_REDIS");
        if (req && strcmp(req, "1") == 0) {
            fprintf(stderr, "%s: FAIL (MECANUM_REQUIRE_REDIS=1): redis-server is not installed\n", test_name);
            return 1;
        }
        printf("%s: SKIPPED: redis-server is not installed (apt-get install redis-server)\n", test_name);
        return 77;
    }
    snprintf(redis_dir, sizeof redis_dir, "/tmp/mecanum-redis-XXXXXX");
    redis_port = free_port();
    if (!mkdtemp(redis_dir) || redis_port <= 0 || redis_start() != 0) {
        fprintf(stderr, "%s: cannot start redis-server\n", test_name);
        return 1;
    }
    return 0;
}

void redis_harness_done(void)
{
    redis_stop();
    char cmd[128];
    snprintf(cmd, sizeof cmd, "rm -rf %s", redis_dir);
    if (system(cmd) != 0)
        fprintf(stderr, "cannot remove %s\n", redis_dir);
}

/* The job's status string (into st) and points_done; -1 if no answer. */
int job_status(int port, const char *id, char *st, size_t cap, long *done)
{
    char path[96];
    snprintf(path, sizeof path, "/api/v1/jobs/%s", id);
    http_reply r;
    if (http_request(port, "GET", path, NULL, NULL, &r) != 0)
        return -1;
    int rc = -1;
    cJSON *j = r.status == 200 ? cJSON_Parse(r.body) : NULL;
    const cJSON *s = cJSON_GetObjectItemCaseSensitive(j, "status");
    const cJSON *d = cJSON_GetObjectItemCaseSensitive(j, "points_done");
    if (cJSON_IsString(s)) {
        snprintf(st, cap, "%s", s->valuestring);
        *done = cJSON_IsNumber(d) ? (long)d->valuedouble : 0;
        rc = 0;
    }
    cJSON_Delete(j);
    http_reply_free(&r);
    return rc;
}

/* Submits body as a job at port; id out.  0 or -1. */
int submit(int port, const char *body, char *id, size_t cap)
{
    http_reply r;
    if (http_request(port, "POST", "/api/v1/sweep", body, ASYNC, &r) != 0)
        return -1;
    int rc = -1;
    cJSON *j = r.status == 202 ? cJSON_Parse(r.body) : NULL;
    const cJSON *i = cJSON_GetObjectItemCaseSensitive(j, "id");
    if (cJSON_IsString(i)) {
        snprintf(id, cap, "%s", i->valuestring);
        rc = 0;
    } else {
        fprintf(stderr, "  submit: %ld %s\n", r.status, r.body);
    }
    cJSON_Delete(j);
    http_reply_free(&r);
    return rc;
}

/* Polls until the job is no longer queued/running (bounded); st out. */
void wait_ended(int port, const char *id, char *st, size_t cap, double limit_s)
{
    long done = 0;
    const double until = now_s() + limit_s;
    st[0] = '\0';
    while (now_s() < until) {
        if (job_status(port, id, st, cap, &done) == 0 && strcmp(st, "queued") != 0 && strcmp(st, "running") != 0)
            return;
        pause_ms(50);
    }
}

/* The job's result body (malloc'd) or NULL. */
char *result_of(int port, const char *id)
{
    char path[112];
    snprintf(path, sizeof path, "/api/v1/jobs/%s/result", id);
    http_reply r;
    if (http_request(port, "GET", path, NULL, NULL, &r) != 0)
        return NULL;
    char *body = r.status == 200 ? strdup(r.body) : NULL;
    if (!body)
        fprintf(stderr, "  result: %ld %s\n", r.status, r.body);
    http_reply_free(&r);
    return body;
}

/* The same sweep run synchronously by a server without Redis. */
char *sync_reference(int port, const char *body)
{
    http_reply r;
    if (http_post_json(port, "/api/v1/sweep", body, &r) != 0)
        return NULL;
    char *out = r.status == 200 ? strdup(r.body) : NULL;
    http_reply_free(&r);
    return out;
}

void kill_replica(test_server *s)
{
    kill(s->pid, SIGKILL);
    waitpid(s->pid, NULL, 0);
    unlink(s->port_file);
}


/* One request from src with Connection: close; the status, 0 if none. */
static int raw_from(const char *src, int port, const char *req, size_t n, char *reply, size_t cap)
{
    const int fd = raw_connect(src, port);
    int status = 0;
    if (fd >= 0 && raw_send_all(fd, req, n) == 0)
        status = raw_read_reply(fd, 60, reply, cap);
    if (fd >= 0)
        close(fd);
    return status;
}

int submit_from(const char *src, int port, const char *body, char *id, size_t cap)
{
    char req[8192], reply[8192];
    const int n = snprintf(req, sizeof req,
                           "POST /api/v1/sweep HTTP/1.1\r\nHost: x\r\nPrefer: respond-async\r\n"
                           "Content-Type: application/json\r\nConnection: close\r\nContent-Length: %zu\r\n\r\n%s",
                           strlen(body), body);
    if (n < 0 || (size_t)n >= sizeof req)
        return 0;
    const int status = raw_from(src, port, req, (size_t)n, reply, sizeof reply);
    const char *b = strstr(reply, "\r\n\r\n");
    cJSON *j = b ? cJSON_Parse(b + 4) : NULL;
    const cJSON *i = cJSON_GetObjectItemCaseSensitive(j, "id");
    const cJSON *code = cJSON_GetObjectItemCaseSensitive(cJSON_GetObjectItemCaseSensitive(j, "error"), "code");
    snprintf(id, cap, "%s", status == 202 && cJSON_IsString(i) ? i->valuestring : cJSON_IsString(code) ? code->valuestring : "");
    cJSON_Delete(j);
    return status;
}

int get_from(const char *src, int port, const char *path, char *body, size_t cap)
{
    char *reply = malloc(cap + 4096);
    const int status = reply ? raw_request_from(src, port, "GET", path, NULL, reply, cap + 4096) : 0;
    const char *b = reply ? strstr(reply, "\r\n\r\n") : NULL;
    snprintf(body, cap, "%s", b ? b + 4 : "");
    free(reply);
    return status;
}
