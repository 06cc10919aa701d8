/*
 * Warm memory over real sockets (server/sched/warm_cache.h): with one
 * worker, the second of two identical 50001-sample simulations gets its
 * series, solver states and reply buffer from the worker's cache (hits on
 * /metrics, no new misses) and faults in fewer than a fifth of its reply's
 * 4 KiB pages, with a byte-identical reply; a reply still being read by a stalled client
 * stays lent (not reused) while the worker serves another request, and
 * comes back when that client goes; the cap holds (--warm-cache), and the
 * documented default is a quarter of the budget over the workers, at most
 * 64 MiB.  Every wait is on /metrics or a reply, never a sleep.
 */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "check.h"
#include "sanitizer.h"
#include "http_client.h"

#define BIG "{\"model\":\"exact\",\"torques\":{\"type\":\"constant\",\"values\":[0.05,0.25,-0.05,0.2]},\"t_end\":10,\"samples\":50001}"
#define MIB (1L << 20)
#define REPLY_BYTES 16000000L /* BIG's reply is 16.6 MB */

static long metric(int port, const char *name)
{
    return http_metric(port, name);
}

/* One BIG simulate; its minor page faults (the whole process's, so also
 * MHD's thread sending it) into *faults.  The reply is kept in *r. */
static void big_request(int port, http_reply *r, long *faults)
{
    const long before = metric(port, "process_minor_page_faults_total");
    CHECK(http_post_json(port, "/api/v1/simulate", BIG, r) == 0 && r->status == 200);
    *faults = metric(port, "process_minor_page_faults_total") - before;
}

static void reuse(int port)
{
    CHECK(metric(port, "mecanum_warm_cache_cap_bytes") == 64 * MIB); /* 1 GiB / 4 / 1 worker, capped */
    http_reply cold, warm;
    long cold_faults, warm_faults;
    big_request(port, &cold, &cold_faults);
    const long misses = metric(port, "mecanum_warm_cache_misses_total");
    const long hits = metric(port, "mecanum_warm_cache_hits_total");
    CHECK(metric(port, "mecanum_warm_cache_idle_bytes") > REPLY_BYTES); /* the reply buffer alone */
    big_request(port, &warm, &warm_faults);
    CHECK(metric(port, "mecanum_warm_cache_misses_total") == misses);
    CHECK(metric(port, "mecanum_warm_cache_hits_total") >= hits + 3); /* states, series, reply */
    /* byte-identical but for the measured wall time, the reply's last field */
    const char *tw = strstr(warm.body, "\"wall_time_s\""), *tc = strstr(cold.body, "\"wall_time_s\"");
    CHECK(tw && tc && tw - warm.body == tc - cold.body && memcmp(warm.body, cold.body, (size_t)(tc - cold.body)) == 0);
    printf("# warm: minor faults, cold request %ld, warm request %ld\n", cold_faults, warm_faults);
    /* Without reuse each 4 KiB page of the reply alone is faulted in once
     * (4000 of them), unless the kernel gives huge pages, which makes the
     * cold count small too; so the bound is on the warm request itself: a
     * fifth of the reply's pages, the target ratio. */
    const long reply_pages = (long)cold.len / 4096;
    if (!TEST_UNDER_SANITIZER) /* shadow memory faults in with the blocks */
        CHECK(warm_faults * 5 < reply_pages);
    http_reply_free(&cold);
    http_reply_free(&warm);
}

/* A client that sends BIG and reads nothing: its reply stays lent. */
static void stalled_reader(int port)
{
    const long lent_before = metric(port, "mecanum_warm_cache_lent_bytes");
    char req[512];
    const int n = snprintf(req, sizeof req,
                           "POST /api/v1/simulate HTTP/1.1\r\nHost: x\r\nContent-Type: application/json\r\n"
                           "Content-Length: %zu\r\n\r\n%s", strlen(BIG), BIG);
    const int fd = raw_connect(NULL, port);
    CHECK(fd >= 0 && raw_send_all(fd, req, (size_t)n) == 0);
    CHECK(http_metric_await_at_least(port, "mecanum_warm_cache_lent_bytes", lent_before + REPLY_BYTES, 20) >=
          lent_before + REPLY_BYTES);
    http_reply other; /* the worker serves others meanwhile, from other blocks */
    long faults;
    big_request(port, &other, &faults);
    CHECK(other.len > (size_t)REPLY_BYTES);
    CHECK(metric(port, "mecanum_warm_cache_lent_bytes") >= lent_before + REPLY_BYTES); /* still out */
    http_reply_free(&other);
    close(fd); /* the client goes: its reply comes back */
    CHECK(http_metric_await_at_most(port, "mecanum_warm_cache_lent_bytes", lent_before, 20) <= lent_before);
}

static void cap(const char *binary)
{
    test_server s;
    const char *args[] = {"--workers", "1", "--quiet", "--warm-cache", "1048576", NULL};
    CHECK(server_spawn(&s, binary, args) == 0);
    http_reply r;
    long faults;
    big_request(s.port, &r, &faults);
    http_reply_free(&r);
    CHECK(metric(s.port, "mecanum_warm_cache_cap_bytes") == MIB);
    CHECK(metric(s.port, "mecanum_warm_cache_idle_bytes") <= MIB);
    CHECK(metric(s.port, "mecanum_warm_cache_released_bytes_total") > REPLY_BYTES);
    CHECK(server_terminate(&s) == 0);

    const char *small_budget[] = {"--workers", "2", "--quiet", "--memory-budget", "268435456", NULL};
    CHECK(server_spawn(&s, binary, small_budget) == 0); /* 256 MiB / 4 / 2 workers: 32 MiB each */
    CHECK(metric(s.port, "mecanum_warm_cache_cap_bytes") == 2 * 32 * MIB);
    CHECK(server_terminate(&s) == 0);
}

int main(int argc, char **argv)
{
    if (argc < 2) {
        fprintf(stderr, "usage: test_warm MECANUM_SERVER\n");
        return 2;
    }
    test_server s;
    const char *args[] = {"--workers", "1", "--quiet", "--memory-budget", "1073741824", NULL};
    CHECK(server_spawn(&s, argv[1], args) == 0);
    reuse(s.port);
    stalled_reader(s.port);
    CHECK(server_terminate(&s) == 0);
    cap(argv[1]);
    return check_summary("test_warm");
}
