/*
 * Many-address attacks on mecanum-server, over real sockets from many
 * loopback addresses (all of 127.0.0.0/8 is local), each attacker address
 * under the per-address connection cap:
 *
 *  1. Trickled bodies fill the connection table: sockets from 12 addresses
 *     send their headers and then a body byte at a time, reconnecting when
 *     closed.  A victim on its own address gets a 501-sample simulation
 *     within VICTIM_LIMIT_S, every try (conn_guard.h: a connection making
 *     no progress is evictable in any phase, and an attacker's reconnect
 *     closes itself rather than another attacker's socket).
 *  2. Half-finished uploads hold the memory budget: sockets from 3
 *     addresses each send most of a 1 MiB body and stop.  The victim's
 *     small simulation is served every try, and the bodies' share of the
 *     budget on /metrics stays within the per-address caps
 *     (upload_share.h).
 *  3. One client's heavy compares hold every worker: a student on another
 *     address is served within STUDENT_LIMIT_S every try, its model run
 *     on a worker in place of a paused heavy one (pool_yield, pool.h).
 *
 * Scaled down from the figures of issue 23 (bench/crowd.py runs those) so
 * that the test is quick and fits a 1024-fd limit, but past what the code
 * before these rules survived: there the victim was refused or timed out.
 *
 * Usage: test_crowd SERVER_BINARY
 */
#define _GNU_SOURCE
#include <errno.h>
#include <pthread.h>
#include <stdatomic.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/resource.h>
#include <sys/socket.h>
#include <unistd.h>

#include <curl/curl.h>

#include "check.h"
#include "http_client.h"
#include "sanitizer.h"

static const char *binary;

/* The promise (docs/server.md) is 1 s; a sanitizer slows the server's every
 * step several times over, and the code before refused the victim outright. */
#define VICTIM_LIMIT_S (TEST_UNDER_SANITIZER ? 4.0 : 1.0)

#define EVICTED "mecanum_connections_closed_total{reason=\"evicted\"}"

static const char SIM_501[] = "{\"t_end\":5,\"samples\":501,\"torques\":{\"type\":\"constant\","
                              "\"values\":[0.05,0.25,-0.05,0.2]}}";

/* One POST of `body` to /api/v1/simulate from the victim's own address
 * (127.0.0.1, no attacker uses it) on a new connection; returns the
 * status (0: refused, closed or no reply within timeout_s), *secs the time
 * from connect to the last byte. */
static int victim_simulate(int port, const char *body, double timeout_s, double *secs)
{
    static char reply[4 << 20];
    char head[256];
    const double t0 = http_mono_s();
    int fd = raw_connect("127.0.0.1", port);
    int st = 0;
    if (fd >= 0) {
        int n = snprintf(head, sizeof head, "POST /api/v1/simulate HTTP/1.1\r\nHost: x\r\nConnection: close\r\n"
                         "Content-Type: application/json\r\nContent-Length: %zu\r\n\r\n", strlen(body));
        if (raw_send_all(fd, head, (size_t)n) == 0 && raw_send_all(fd, body, strlen(body)) == 0)
            st = raw_read_reply(fd, timeout_s, reply, sizeof reply);
        close(fd);
    }
    *secs = http_mono_s() - t0;
    return st;
}

/* ---- 1. trickled bodies ---- */

enum { ADDRESSES = 12 };

typedef struct trickle {
    int port, sockets;
    int *fds;
    atomic_int stop;
    atomic_long reconnects;
} trickle;

static void attacker_addr(int i, char *buf, size_t cap)
{
    snprintf(buf, cap, "127.0.1.%d", 1 + i % ADDRESSES);
}

/* A socket whose headers announce a body it will never finish. */
static int trickler_open(int port, int i)
{
    static const char head[] = "POST /api/v1/simulate HTTP/1.1\r\nHost: x\r\nContent-Type: application/json\r\n"
                               "Content-Length: 100000\r\n\r\n{";
    char from[32];
    attacker_addr(i, from, sizeof from);
    int fd = raw_connect(from, port);
    if (fd >= 0 && send(fd, head, sizeof head - 1, MSG_NOSIGNAL | MSG_DONTWAIT) != (ssize_t)(sizeof head - 1)) {
        close(fd);
        fd = -1;
    }
    return fd;
}

/* The server closed it (or reset it): a peek reads end-of-file or an error. */
static int closed_by_server(int fd)
{
    char c;
    const ssize_t n = recv(fd, &c, 1, MSG_PEEK | MSG_DONTWAIT);
    return n == 0 || (n < 0 && errno != EAGAIN && errno != EWOULDBLOCK && errno != EINTR);
}

/* Every 20 ms one more body byte on each socket; a closed one is opened
 * again, as an attacker keeping the table full would. */
static void *trickle_main(void *arg)
{
    trickle *t = arg;
    while (!atomic_load(&t->stop)) {
        for (int i = 0; i < t->sockets && !atomic_load(&t->stop); i++) {
            if (t->fds[i] >= 0 && (closed_by_server(t->fds[i]) ||
                                   send(t->fds[i], " ", 1, MSG_NOSIGNAL | MSG_DONTWAIT) < 0)) {
                close(t->fds[i]);
                t->fds[i] = -1;
            }
            if (t->fds[i] < 0) {
                t->fds[i] = trickler_open(t->port, i);
                atomic_fetch_add(&t->reconnects, 1);
            }
        }
        usleep(20000); /* the attacker's pace, not a wait for the server */
    }
    return NULL;
}

static void test_trickled_bodies(void)
{
    enum { SOCKETS = 600, TABLE = 200, TRIES = 8 };
    test_server s;
    const char *args[] = {"--max-connections", "200", "--quiet", NULL};
    CHECK(server_spawn(&s, binary, args) == 0);
    trickle t = {.port = s.port, .sockets = SOCKETS, .fds = malloc(SOCKETS * sizeof(int))};
    int opened = 0;
    for (int i = 0; i < SOCKETS; i++)
        opened += (t.fds[i] = trickler_open(s.port, i)) >= 0;
    pthread_t th;
    CHECK(pthread_create(&th, NULL, trickle_main, &t) == 0);
    /* the table is full (up to the places kept free, conn_guard.c) */
    const long full = http_metric_await_at_least(s.port, "mecanum_connections_open", TABLE - 12, 30);
    int served = 0;
    double worst = 0;
    for (int k = 0; k < TRIES; k++) {
        double secs;
        const int st = victim_simulate(s.port, SIM_501, 10, &secs);
        served += st == 200 && secs < VICTIM_LIMIT_S;
        worst = secs > worst ? secs : worst;
        if (st != 200)
            printf("# try %d: status %d after %.2f s\n", k, st, secs);
    }
    atomic_store(&t.stop, 1);
    pthread_join(th, NULL);
    const long evicted = http_metric(s.port, EVICTED);
    const long refused = http_metric(s.port, "mecanum_connections_closed_total{reason=\"table_full\"}");
    printf("# trickled bodies: %d sockets from %d addresses (table %d, %ld open), %ld reconnects; victim served %d of %d "
           "within %.0f s, slowest %.3f s; %ld evicted, %ld new ones closed (table full)\n",
           opened, ADDRESSES, TABLE, full, atomic_load(&t.reconnects), served, TRIES, VICTIM_LIMIT_S, worst, evicted, refused);
    CHECK(opened == SOCKETS);
    CHECK(served == TRIES);
    CHECK(evicted > 0 && refused > 0); /* the victim made room; the attackers closed their own */
    for (int i = 0; i < SOCKETS; i++)
        if (t.fds[i] >= 0)
            close(t.fds[i]);
    free(t.fds);
    CHECK(server_terminate(&s) == 0);
}

/* ---- 2. half-finished uploads ---- */

/* Bytes in the kernel's queues of every TCP connection to or from `port`
 * (/proc/net/tcp: unacknowledged sends, unread receipts); -1 if unreadable. */
static long port_queues(int port)
{
    FILE *f = fopen("/proc/net/tcp", "r");
    if (!f)
        return -1;
    char line[512];
    long sum = 0;
    unsigned lport, rport;
    unsigned long tx, rx;
    while (fgets(line, sizeof line, f))
        if (sscanf(line, " %*d: %*8s:%x %*8s:%x %*x %lx:%lx", &lport, &rport, &tx, &rx) == 4 &&
            ((int)lport == port || (int)rport == port))
            sum += (long)(tx + rx);
    fclose(f);
    return sum;
}

/* Waits (polling every 10 ms, at most limit_s) until the server has read
 * everything sent to it; returns the bytes still queued then. */
static long await_queues_empty(int port, double limit_s)
{
    const double until = http_mono_s() + limit_s;
    long q;
    while ((q = port_queues(port)) != 0 && http_mono_s() < until)
        usleep(10000); /* a poll of the kernel's counters, as http_metric_await polls /metrics */
    return q;
}

static void test_half_uploads(void)
{
    enum { PER_ADDRESS = 40, UPLOADERS = 3 * PER_ADDRESS, TRIES = 6 };
    const size_t mib = (size_t)1 << 20, sent = 600 << 10; /* of 1 MiB: the buffer doubles to 1 MiB */
    test_server s;
    const char *args[] = {"--memory-budget", "67108864", "--quiet", NULL}; /* 64 MiB */
    CHECK(server_spawn(&s, binary, args) == 0);
    char *part = malloc(sent);
    memset(part, ' ', sent);
    part[0] = '{';
    static int fds[UPLOADERS];
    int opened = 0;
    for (int i = 0; i < UPLOADERS; i++) {
        char from[32], head[256];
        snprintf(from, sizeof from, "127.0.2.%d", 1 + i % 3);
        fds[i] = raw_connect(from, s.port);
        int n = snprintf(head, sizeof head, "POST /api/v1/simulate HTTP/1.1\r\nHost: x\r\nContent-Type: "
                         "application/json\r\nContent-Length: %zu\r\n\r\n", mib);
        if (fds[i] >= 0 && (raw_send_all(fds[i], head, (size_t)n) != 0 || raw_send_all(fds[i], part, sent) != 0)) {
            close(fds[i]);
            fds[i] = -1;
        }
        opened += fds[i] >= 0;
    }
    /* every byte sent has been read by the server (kept, or dropped for a
     * 503 after the body): nothing left in any queue of its connections */
    const long in = await_queues_empty(s.port, 30);
    CHECK(http_metric(s.port, "mecanum_request_body_bytes_total") >= (long)(UPLOADERS * sent));
    const long held = http_metric(s.port, "mecanum_budget_used_bytes");
    int served = 0;
    double worst = 0;
    for (int k = 0; k < TRIES; k++) {
        double secs;
        const int st = victim_simulate(s.port, SIM_501, 10, &secs);
        served += st == 200 && secs < VICTIM_LIMIT_S;
        worst = secs > worst ? secs : worst;
        if (st != 200)
            printf("# try %d: status %d after %.2f s\n", k, st, secs);
    }
    const long refused = http_metric(s.port, "mecanum_upload_share_refusals_total");
    const long per_address = http_metric(s.port, "mecanum_upload_share_per_address_bytes");
    const long used = http_metric(s.port, "mecanum_upload_share_used_bytes");
    printf("# half uploads: %d sockets from 3 addresses sent %zu kB of 1 MiB each (budget 64 MiB); bodies' share "
           "%ld bytes (per address %ld), budget used %ld; %ld refused; victim served %d of %d, slowest %.3f s\n",
           opened, sent >> 10, used, per_address, held, refused, served, TRIES, worst);
    CHECK(opened == UPLOADERS && in == 0);
    CHECK(refused >= 3);
    CHECK(per_address > 0 && used <= 3 * per_address);
    CHECK(served == TRIES);
    for (int i = 0; i < UPLOADERS; i++)
        if (fds[i] >= 0)
            close(fds[i]);
    free(part);
    CHECK(server_terminate(&s) == 0);
}

/* ---- 3. a heavy neighbour ---- */

/* three models of ~1.3 s of solver work each, unloaded (a 1 kHz sine caps the step) */
static const char HEAVY[] = "{\"models\":[\"exact\",\"approximate\",\"approximate_nonholonomic\"],\"t_end\":90,"
                            "\"samples\":3,\"torques\":{\"type\":\"sine\",\"amplitude\":[0.1,0.1,0.1,0.1],"
                            "\"frequency\":[1000,1000,1000,1000]}}";
static const char LIGHT[] = "{\"torques\":{\"type\":\"constant\",\"values\":[0.05,0.25,-0.05,0.2]},\"t_end\":1,"
                            "\"samples\":11}";

/* A light run takes milliseconds, a step chunk of a heavy one less: the
 * limit is for a loaded machine; the code before made the student wait for
 * a heavy model to end (over a second, more under a sanitizer). */
#define STUDENT_LIMIT_S (TEST_UNDER_SANITIZER ? 1.0 : 0.5)

static int heavy_open(int port)
{
    int fd = raw_connect("127.0.3.1", port);
    char req[1024];
    int n = snprintf(req, sizeof req, "POST /api/v1/compare HTTP/1.1\r\nHost: x\r\nContent-Type: application/json\r\n"
                     "Content-Length: %zu\r\n\r\n%s", strlen(HEAVY), HEAVY);
    if (fd >= 0 && raw_send_all(fd, req, (size_t)n) != 0) {
        close(fd);
        fd = -1;
    }
    return fd;
}

static void test_heavy_neighbour(void)
{
    enum { TRIES = 3 };
    test_server s;
    const char *args[] = {"--workers", "2", "--quiet", NULL};
    CHECK(server_spawn(&s, binary, args) == 0);
    const int heavy[2] = {heavy_open(s.port), heavy_open(s.port)}; /* 6 models, 2 workers */
    CHECK(heavy[0] >= 0 && heavy[1] >= 0);
    CHECK(http_metric_await_at_least(s.port, "mecanum_workers_busy", 2, 10) >= 2);
    double worst;
    const int served = raw_post_tries("127.0.3.2", s.port, "/api/v1/simulate", LIGHT, TRIES, STUDENT_LIMIT_S, 30, &worst);
    const long preempted = http_metric(s.port, "mecanum_pool_preemptions_total");
    const long busy = http_metric(s.port, "mecanum_workers_busy");
    printf("# heavy neighbour: 2 compares of 3 ~1.3 s models from 127.0.3.1 on 2 workers; student on 127.0.3.2 "
           "served %d of %d within %.1f s, slowest %.3f s; %ld preemptions, %ld workers still busy\n",
           served, TRIES, STUDENT_LIMIT_S, worst, preempted, busy);
    CHECK(served == TRIES);
    CHECK(preempted >= TRIES);
    CHECK(busy == 2); /* the heavy work still ran meanwhile: the student did not wait for its end */
    close(heavy[0]); /* its client hangs up: the work stops (conn_guard.h) */
    close(heavy[1]);
    CHECK(server_terminate(&s) == 0);
}

int main(int argc, char **argv)
{
    if (argc < 2) {
        fprintf(stderr, "usage: test_crowd SERVER_BINARY\n");
        return 2;
    }
    binary = argv[1];
    struct rlimit fdlim;
    if (getrlimit(RLIMIT_NOFILE, &fdlim) == 0 && fdlim.rlim_cur < 1024) {
        printf("# skipped: %llu file descriptors allowed, 1024 needed\n", (unsigned long long)fdlim.rlim_cur);
        return 77;
    }
    curl_global_init(CURL_GLOBAL_ALL);
    test_trickled_bodies();
    test_half_uploads();
    test_heavy_neighbour();
    curl_global_cleanup();
    return check_summary("test_crowd");
}
