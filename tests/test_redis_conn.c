/*
 * test_redis_conn.c - server/jobs/redis/client/redis_conn.c connects through the resolver and
 * never looks a name up on the caller's thread.
 *
 * test_redis_resolve checks the resolver alone, and test_redis uses a host
 * name that resolves at once; neither would notice redis_conn going back to
 * handing hiredis the host NAME (hiredis then calls getaddrinfo on the
 * caller's thread, libmicrohttpd's, where a slow DNS held every client for
 * up to 40 s).  Here:
 *
 *  - The test links redis_conn.c, redis_resolve.c and redis_url.c with
 *    -Wl,--wrap=getaddrinfo (tests/CMakeLists.txt).  That wraps the calls in
 *    OUR objects only; hiredis's own getaddrinfo (in libhiredis.so) is the
 *    C library's and knows nothing of the test's names.
 *  - The wrapper answers "gate.test" with 127.0.0.1 once the test opens the
 *    gate, and records any call made on the test's (the caller's) thread.
 *  - A fake Redis on 127.0.0.1 answers every command with +PONG.
 *
 * So: while the lookup is held, redis_conn_ensure and redis_conn_cmd must
 * answer "not connected" at once (if either waited for the lookup, the test
 * would hang and ctest's timeout fails it); once it answers, PING must reach
 * the fake Redis, which only the resolver's numeric address can do, since
 * the C library cannot resolve "gate.test"; and no lookup may have run on
 * the caller's thread.  No timed assertions: waits are loops with a
 * generous cap that only detect a hang.
 */
#include <arpa/inet.h>
#include <netdb.h>
#include <netinet/in.h>
#include <pthread.h>
#include <stdatomic.h>
#include <stdio.h>
#include <string.h>
#include <sys/socket.h>
#include <time.h>
#include <unistd.h>

#include "check.h"
#include "jobs/redis/client/redis_conn.h"
#include "jobs/redis/client/redis_resolve.h"
#include "jobs/redis/client/redis_url.h"

int __real_getaddrinfo(const char *node, const char *service, const struct addrinfo *hints,
                       struct addrinfo **res);
int __wrap_getaddrinfo(const char *node, const char *service, const struct addrinfo *hints,
                       struct addrinfo **res);

static pthread_t caller;
static pthread_mutex_t gate_lock = PTHREAD_MUTEX_INITIALIZER;
static pthread_cond_t gate_cond = PTHREAD_COND_INITIALIZER;
static int gate_entered, gate_open;
static atomic_int lookups, lookups_on_caller;

int __wrap_getaddrinfo(const char *node, const char *service, const struct addrinfo *hints,
                       struct addrinfo **res)
{
    atomic_fetch_add(&lookups, 1);
    if (pthread_equal(pthread_self(), caller))
        atomic_fetch_add(&lookups_on_caller, 1);
    if (strcmp(node, "gate.test") != 0)
        return __real_getaddrinfo(node, service, hints, res);
    pthread_mutex_lock(&gate_lock);
    gate_entered = 1;
    pthread_cond_broadcast(&gate_cond);
    while (!gate_open)
        pthread_cond_wait(&gate_cond, &gate_lock);
    pthread_mutex_unlock(&gate_lock);
    return __real_getaddrinfo("127.0.0.1", service, hints, res);
}

/* The fake Redis: one client at a time; +PONG for every read, and after
 * it an unasked +STALE for a read holding STALE; it closes the
 * connection after answering one holding BYE (as a restarted Redis). */
static int listen_fd = -1;

static void *fake_redis(void *arg)
{
    (void)arg;
    for (;;) {
        int c = accept(listen_fd, NULL, NULL);
        if (c < 0)
            return NULL; /* the test closed the listener */
        char buf[512];
        ssize_t n;
        while ((n = read(c, buf, sizeof buf - 1)) > 0) {
            buf[n] = '\0';
            const char *reply = strstr(buf, "STALE") ? "+PONG\r\n+STALE\r\n" : "+PONG\r\n";
            if (write(c, reply, strlen(reply)) != (ssize_t)strlen(reply) || strstr(buf, "BYE"))
                break;
        }
        close(c);
    }
}

static int start_fake_redis(pthread_t *t)
{
    struct sockaddr_in a = {.sin_family = AF_INET, .sin_addr.s_addr = htonl(INADDR_LOOPBACK)};
    socklen_t len = sizeof a;
    listen_fd = socket(AF_INET, SOCK_STREAM, 0);
    if (listen_fd < 0 || bind(listen_fd, (struct sockaddr *)&a, sizeof a) != 0 || listen(listen_fd, 4) != 0 ||
        getsockname(listen_fd, (struct sockaddr *)&a, &len) != 0 || pthread_create(t, NULL, fake_redis, NULL) != 0)
        return -1;
    return ntohs(a.sin_port);
}

static void nap(void)
{
    nanosleep(&(struct timespec){.tv_sec = 0, .tv_nsec = 2000000}, NULL);
}

static int is_pong(redisReply *r)
{
    const int ok = redis_reply_is(r, REDIS_REPLY_STATUS) && strcmp(r->str, "PONG") == 0;
    if (r)
        freeReplyObject(r);
    return ok;
}

static void test_connects_through_the_resolver(int port)
{
    char text[64], why[128];
    snprintf(text, sizeof text, "redis://gate.test:%d", port);
    redis_url url;
    CHECK(redis_url_parse(text, &url, why, sizeof why) == 0);
    redis_resolver *res = NULL;
    CHECK(redis_resolver_new(url.host, &res) == 0);
    redis_conn c;
    redis_conn_init(&c, &url, res, "test");

    /* The first command starts the lookup and answers at once, unconnected. */
    CHECK(redis_conn_ensure(&c) == 0);
    pthread_mutex_lock(&gate_lock);
    while (!gate_entered)
        pthread_cond_wait(&gate_cond, &gate_lock);
    pthread_mutex_unlock(&gate_lock);
    /* While the lookup is held, every call still answers at once. */
    for (int i = 0; i < 3; i++) {
        CHECK(redis_conn_ensure(&c) == 0);
        CHECK(redis_conn_cmd(&c, "PING") == NULL);
    }
    CHECK(atomic_load(&c.up) == 0);

    pthread_mutex_lock(&gate_lock);
    gate_open = 1;
    pthread_cond_broadcast(&gate_cond);
    pthread_mutex_unlock(&gate_lock);
    int connected = 0;
    for (int i = 0; i < 15000 && !connected; i++) { /* hang detector: 30 s */
        connected = redis_conn_ensure(&c);
        if (!connected)
            nap();
    }
    CHECK(connected);
    CHECK(is_pong(redis_conn_cmd(&c, "PING")));
    CHECK(atomic_load(&c.up) == 1);
    CHECK(atomic_load(&lookups) >= 1);
    CHECK(atomic_load(&lookups_on_caller) == 0);

    /* A lost connection reconnects to the address found, again without a
     * lookup on this thread (the refresh it asks for runs on its own). */
    redis_conn_drop(&c, "test");
    connected = 0;
    for (int i = 0; i < 15000 && !connected; i++) {
        connected = redis_conn_ensure(&c);
        if (!connected)
            nap();
    }
    CHECK(connected);
    CHECK(is_pong(redis_conn_cmd(&c, "PING")));
    CHECK(atomic_load(&c.reconnects) == 1);
    CHECK(atomic_load(&lookups_on_caller) == 0);

    /* A reply nobody asked for (as a pipeline cut short would leave) is
     * never read as the next command's: the connection is replaced. */
    CHECK(is_pong(redis_conn_cmd(&c, "PING STALE")));
    for (int i = 0; i < 3; i++) /* each answer its own, whenever the +STALE arrived */
        CHECK(is_pong(redis_conn_cmd(&c, "PING")));
    /* Closed by Redis while idle (a restart): the next command reconnects
     * at once, rather than failing and waiting RETRY_S. */
    const unsigned long before = atomic_load(&c.reconnects);
    CHECK(is_pong(redis_conn_cmd(&c, "PING BYE")));
    int closed = 0; /* until the fake's close has arrived */
    for (int i = 0; i < 15000 && !closed; i++) {
        char b;
        closed = recv(c.ctx->fd, &b, 1, MSG_PEEK | MSG_DONTWAIT) == 0;
        if (!closed)
            nap();
    }
    CHECK(closed);
    CHECK(is_pong(redis_conn_cmd(&c, "PING")));
    CHECK(atomic_load(&c.reconnects) == before + 1);

    redis_conn_close(&c);
    redis_resolver_free(res);
}

int main(void)
{
    caller = pthread_self();
    pthread_t t;
    const int port = start_fake_redis(&t);
    CHECK(port > 0);
    if (port <= 0)
        return check_summary("test_redis_conn");
    test_connects_through_the_resolver(port);
    shutdown(listen_fd, SHUT_RDWR);
    close(listen_fd);
    pthread_join(t, NULL);
    return check_summary("test_redis_conn");
}
