/* redis_conn.c - see redis_conn.h. */
#include "redis_conn.h"

#include <arpa/inet.h>
#include <errno.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/socket.h>
#include <sys/time.h>

#include "base/clock.h"

#define RETRY_S 1.0
/* Redis on the same network answers in well under a millisecond; a second
 * means it is gone or stuck, and no caller should wait longer. */
static const struct timeval TIMEOUT = {.tv_sec = 1, .tv_usec = 0};
static const struct timeval CONNECT_TIMEOUT = {.tv_sec = 0, .tv_usec = 500000};

void redis_conn_init(redis_conn *c, const redis_url *url, redis_resolver *res, const char *who)
{
    memset(c, 0, sizeof *c);
    c->url = *url;
    c->res = res;
    c->who = who;
    atomic_init(&c->up, 0);
    atomic_init(&c->reconnects, 0);
}

int redis_reply_is(const redisReply *r, int type)
{
    return r && r->type == type;
}

long long redis_reply_ll(const redisReply *r, long long dflt)
{
    if (redis_reply_is(r, REDIS_REPLY_INTEGER))
        return r->integer;
    if (redis_reply_is(r, REDIS_REPLY_STRING) && r->len > 0) {
        char *end = NULL;
        errno = 0;
        long long v = strtoll(r->str, &end, 10);
        if (errno == 0 && end == r->str + r->len)
            return v;
    }
    return dflt;
}

void redis_conn_drop(redis_conn *c, const char *why)
{
    if (c->ctx) {
        if (!c->logged_down)
            fprintf(stderr, "mecanum-server: redis (%s): lost %s:%d: %s; reconnecting every %g s\n", c->who,
                    c->url.host, c->url.port, why, RETRY_S);
        c->logged_down = 1;
        redisFree(c->ctx);
        c->ctx = NULL;
    }
    c->unread = 0;
    atomic_store(&c->up, 0);
    redis_resolver_refresh(c->res, RETRY_S);
    c->retry_at = clock_mono_s() + RETRY_S;
}

/* One command on a fresh context during the handshake: OK or fail. */
static int handshake_ok(redisContext *ctx, redisReply *r)
{
    const int ok = r && r->type != REDIS_REPLY_ERROR && ctx->err == 0;
    if (r && r->type == REDIS_REPLY_ERROR)
        fprintf(stderr, "mecanum-server: redis: %s\n", r->str);
    if (r)
        freeReplyObject(r);
    return ok;
}

static int handshake(redis_conn *c, redisContext *ctx)
{
    if (redisSetTimeout(ctx, TIMEOUT) != REDIS_OK)
        return 0;
    if (c->url.password[0]) {
        redisReply *r = c->url.user[0] ? redisCommand(ctx, "AUTH %s %s", c->url.user, c->url.password)
                                       : redisCommand(ctx, "AUTH %s", c->url.password);
        if (!handshake_ok(ctx, r))
            return 0;
    }
    if (c->url.db != 0 && !handshake_ok(ctx, redisCommand(ctx, "SELECT %d", c->url.db)))
        return 0;
    return 1;
}

/* No address, or one that did not answer: ask for a fresh lookup (the name
 * may point elsewhere now, as after a container's restart). */
static void not_reached(redis_conn *c, const char *addr, const char *why)
{
    if (!c->logged_down)
        fprintf(stderr, "mecanum-server: redis (%s): cannot reach %s:%d%s%s: %s; retrying every %g s\n", c->who,
                c->url.host, c->url.port, addr[0] ? " at " : "", addr, why, RETRY_S);
    c->logged_down = 1;
    redis_resolver_refresh(c->res, RETRY_S);
}

/* 1 when the idle connection has something to say: Redis closed it (a
 * restart, its timeout) or sent bytes nobody asked for (in hiredis's
 * buffer, or still in the socket).  Either way the next command on it
 * would fail or read the wrong reply. */
static int gone_stale(const redis_conn *c)
{
    const redisReader *rd = c->ctx->reader;
    if (rd && rd->pos < rd->len)
        return 1;
    char b;
    const ssize_t n = recv(c->ctx->fd, &b, 1, MSG_PEEK | MSG_DONTWAIT);
    return n >= 0 || (errno != EAGAIN && errno != EWOULDBLOCK && errno != EINTR);
}

int redis_conn_ensure(redis_conn *c)
{
    if (c->ctx && c->unread == 0 && gone_stale(c)) {
        /* not a failure of Redis: reconnect now, not after RETRY_S, so the
         * first request after a Redis restart does not get a 503 */
        redis_conn_drop(c, "closed by Redis, or holding a reply nobody asked for");
        c->retry_at = 0;
    }
    if (c->ctx)
        return 1;
    if (clock_mono_s() < c->retry_at)
        return 0;
    char addr[INET6_ADDRSTRLEN] = "";
    if (!redis_resolver_addr(c->res, addr, sizeof addr)) {
        not_reached(c, addr, "no address for the name yet (looked up on a thread of its own)");
        return 0; /* no retry_at: the address may come any moment */
    }
    redisContext *ctx = redisConnectWithTimeout(addr, c->url.port, CONNECT_TIMEOUT);
    if (!ctx || ctx->err || !handshake(c, ctx)) {
        not_reached(c, addr, ctx && ctx->err ? ctx->errstr : "handshake failed");
        if (ctx)
            redisFree(ctx);
        c->retry_at = clock_mono_s() + RETRY_S;
        return 0;
    }
    c->ctx = ctx;
    fprintf(stderr, "mecanum-server: redis (%s): %s %s:%d (%s)\n", c->who,
            c->ever_up ? "reconnected to" : "connected to", c->url.host, c->url.port, addr);
    if (c->ever_up)
        atomic_fetch_add(&c->reconnects, 1);
    c->ever_up = 1;
    c->logged_down = 0;
    atomic_store(&c->up, 1);
    return 1;
}

/* After a command: NULL means the connection is unusable now. */
static redisReply *checked(redis_conn *c, void *reply)
{
    if (!reply || c->ctx->err) {
        char why[128];
        snprintf(why, sizeof why, "%s", c->ctx->err ? c->ctx->errstr : "no reply");
        if (reply)
            freeReplyObject(reply);
        redis_conn_drop(c, why);
        return NULL;
    }
    return reply;
}

redisReply *redis_conn_cmd(redis_conn *c, const char *fmt, ...)
{
    if (!redis_conn_ensure(c))
        return NULL;
    va_list ap;
    va_start(ap, fmt);
    void *reply = redisvCommand(c->ctx, fmt, ap);
    va_end(ap);
    return checked(c, reply);
}

redisReply *redis_conn_argv(redis_conn *c, int argc, const char **argv, const size_t *lens)
{
    if (!redis_conn_ensure(c))
        return NULL;
    return checked(c, redisCommandArgv(c->ctx, argc, argv, lens));
}

int redis_conn_append_argv(redis_conn *c, int argc, const char **argv, const size_t *lens)
{
    if (!redis_conn_ensure(c))
        return -ENOTCONN;
    if (redisAppendCommandArgv(c->ctx, argc, argv, lens) != REDIS_OK) {
        /* the commands appended before it would answer later callers */
        redis_conn_drop(c, "a pipelined command could not be appended");
        return -ENOMEM;
    }
    c->unread++;
    return 0;
}

redisReply *redis_conn_get_reply(redis_conn *c)
{
    if (!c->ctx)
        return NULL;
    void *reply = NULL;
    if (redisGetReply(c->ctx, &reply) != REDIS_OK)
        reply = NULL;
    if (c->unread > 0)
        c->unread--;
    return checked(c, reply);
}

void redis_conn_discard(redis_conn *c, const char *why)
{
    if (c->unread > 0)
        redis_conn_drop(c, why);
}

void redis_conn_close(redis_conn *c)
{
    if (c->ctx)
        redisFree(c->ctx);
    c->ctx = NULL;
    atomic_store(&c->up, 0);
}
