/*
 * redis_conn.h - one hiredis connection that reconnects by itself.
 *
 * A command that fails on the connection (refused, reset, timed out)
 * drops the context; the next command reconnects, at most once per
 * RETRY_S, so a Redis that is down costs each caller one fast failure
 * instead of a connect timeout per request.  The host's address comes from
 * a redis_resolver: connecting never waits for DNS (redis_resolve.h), and
 * a failed connect or a lost connection asks it for a fresh lookup.  Losing and regaining the
 * connection is logged once each (stderr) and counted (reconnects).
 *
 * Threads: hiredis contexts are not thread-safe, so neither is this: each
 * redis_conn belongs to one thread at a time.  The caller either keeps it
 * on one thread (the sweep dispatcher's) or holds its own mutex around
 * every call (the HTTP side's, see redis_requests.c).
 *
 * Replies: redis_conn_cmd returns the reply (the caller frees it with
 * freeReplyObject) for every answer, REDIS_REPLY_ERROR included, and NULL
 * only when there was no answer (not connected or the connection broke);
 * the caller checks the reply's type before reading it.
 */
#ifndef MECANUM_REDIS_CONN_H
#define MECANUM_REDIS_CONN_H

#include <hiredis/hiredis.h>
#include <stdatomic.h>
#include <stddef.h>

#include "redis_resolve.h"
#include "redis_url.h"

typedef struct redis_conn {
    redis_url url;
    redis_resolver *res;  /* borrowed: shared by the connections to one Redis */
    const char *who;      /* for the log: "dispatcher", "requests" */
    redisContext *ctx;    /* NULL: not connected */
    double retry_at;      /* clock_mono_s() before which no reconnect is tried */
    int ever_up, logged_down;
    unsigned unread;      /* pipelined commands whose replies are not read yet */
    atomic_int up;        /* read by /metrics from other threads */
    atomic_ulong reconnects;
} redis_conn;

/* Does not connect (the first command does).  res and who must outlive c. */
void redis_conn_init(redis_conn *c, const redis_url *url, redis_resolver *res, const char *who);

/* 1 if connected now, else tries to (rate-limited) and says so. */
int redis_conn_ensure(redis_conn *c);

/* A command (hiredis format); see "Replies" above. */
redisReply *redis_conn_cmd(redis_conn *c, const char *fmt, ...);
redisReply *redis_conn_argv(redis_conn *c, int argc, const char **argv, const size_t *lens);

/* Pipelining: append n commands, then read each answer with
 * redis_conn_get_reply (NULL: the connection broke; stop reading).  An
 * append that fails drops the connection, so no reply of the commands
 * before it is left for a later caller to read as its own; a caller that
 * stops reading early calls redis_conn_discard for the same reason.
 * Before a command on an idle connection, one that Redis closed (or that
 * holds bytes nobody asked for) is replaced at once, without the RETRY_S
 * wait. */
int redis_conn_append_argv(redis_conn *c, int argc, const char **argv, const size_t *lens);
redisReply *redis_conn_get_reply(redis_conn *c);
/* Drops the connection if replies are left unread (why: for the log). */
void redis_conn_discard(redis_conn *c, const char *why);

/* Drops the context (used when a reply made no sense: start clean). */
void redis_conn_drop(redis_conn *c, const char *why);
void redis_conn_close(redis_conn *c);

/* Reply helpers: r is non-NULL and of that type. */
int redis_reply_is(const redisReply *r, int type);
/* An integer reply, or a string holding a whole number; else dflt. */
long long redis_reply_ll(const redisReply *r, long long dflt);

#endif
