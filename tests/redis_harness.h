/*
 * redis_harness.h - what the Redis tests (test_redis.c, test_redis_faults.c)
 * share: one real redis-server (Debian's) on a free loopback port, started
 * and stopped here, commands sent to it over a socket of its own, and the
 * job API of a mecanum-server (submit, poll, result).  No assertions here
 * (check.h counts per test file): every function returns what it saw.
 */
#ifndef MECANUM_REDIS_HARNESS_H
#define MECANUM_REDIS_HARNESS_H

#include <stddef.h>
#include <sys/types.h>

#include "http_client.h"

extern char redis_dir[64]; /* its AOF's directory (mkdtemp'd by redis_harness_init) */
extern int redis_port;
extern pid_t redis_pid;
/* Extra arguments of every redis_start (NULL-terminated, or NULL). */
extern const char *const *redis_extra_args;

double now_s(void);
void pause_ms(long ms); /* between the polls of a bounded loop */
int free_port(void);

/* 77 (skip) or 1 (MECANUM_REQUIRE_REDIS=1) when redis-server is missing,
 * 1 if it cannot start, else 0 with Redis running (AOF on). */
int redis_harness_init(const char *test_name);
/* Starts (or restarts) redis-server on redis_port with redis_dir; 0 or -1. */
int redis_start(void);
/* SIGTERM: Redis flushes its AOF and exits. */
void redis_stop(void);
/* Stops Redis and deletes its directory. */
void redis_harness_done(void);

/* One command (inline or RESP) to the test's Redis, then QUIT: the whole
 * answer, NUL-terminated, in buf (its QUIT's +OK cut off).  The bytes, or -1. */
ssize_t redis_query(const char *cmd, size_t len, char *buf, size_t cap);
/* As redis_query for a text command. */
ssize_t redis_inline(const char *cmd, char *buf, size_t cap);
int redis_ok(const char *cmd);   /* 1 if it answered +OK */
long redis_int(const char *cmd); /* its integer answer, or -1 */
int redis_pong(void);

/* The job API. */
int job_status(int port, const char *id, char *st, size_t cap, long *done);
/* POST body as a job; its id into id.  0 or -1 (the reply on stderr). */
int submit(int port, const char *body, char *id, size_t cap);
/* As submit, from source address src (the server's client identity): the
 * HTTP status, 0 if no reply; into id the job's id (202) or the error's
 * code. */
int submit_from(const char *src, int port, const char *body, char *id, size_t cap);
/* GET path from src: the HTTP status, 0 if no reply; the reply's body into body. */
int get_from(const char *src, int port, const char *path, char *body, size_t cap);
/* Polls until the job is neither queued nor running, limit_s at most; st out. */
void wait_ended(int port, const char *id, char *st, size_t cap, double limit_s);
/* The job's result body (malloc'd), or NULL. */
char *result_of(int port, const char *id);
/* The same sweep run synchronously (a server without Redis). */
char *sync_reference(int port, const char *body);
/* kill -9 and reap. */
void kill_replica(test_server *s);

#endif
