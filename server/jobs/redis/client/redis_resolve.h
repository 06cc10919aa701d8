/*
 * redis_resolve.h - Redis's host name, looked up off the callers' threads.
 *
 * Why: hiredis resolves the host it connects to with getaddrinfo(3), and
 * its connect timeout does not cover that lookup.  A resolver that does not
 * answer (a container network's DNS just after start, a search domain sent
 * to an unreachable upstream) held libmicrohttpd's thread, and with it
 * every client, for 10-40 s.  Here the lookup runs on a thread of its own;
 * callers only copy the last address found, and get "none yet" at once.
 *
 * Numeric hosts (10.0.0.5, ::1) are taken as they are: no thread, no DNS.
 *
 * Threads: every function may be called from any thread.  At most one
 * lookup runs per resolver at a time; it is detached, holds a reference to
 * the shared state, and frees that state itself if it finishes after
 * redis_resolver_free (which therefore never waits for DNS).
 *
 * Not supported: more than the first address of a name (hiredis is given
 * one address; a name with several is not load-balanced or failed over).
 */
#ifndef MECANUM_REDIS_RESOLVE_H
#define MECANUM_REDIS_RESOLVE_H

#include <stddef.h>

typedef struct redis_resolver redis_resolver;

/* A resolver for host (copied), with no lookup started yet.  Returns 0 or
 * a negative errno (then *out is NULL). */
int redis_resolver_new(const char *host, redis_resolver **out);

/* Copies the last address found, as a numeric string, into out (cap
 * bytes).  Returns 1, or 0 when none has been found yet.  Never blocks on
 * DNS. */
int redis_resolver_addr(redis_resolver *r, char *out, size_t cap);

/* Starts a new lookup unless one is running or the last one started less
 * than min_gap_s ago (a name that does not resolve is not hammered).  The
 * old address stays in use until a lookup finds another.  Returns 1 if a
 * lookup was started. */
int redis_resolver_refresh(redis_resolver *r, double min_gap_s);

/* How many lookups finished, and how many of them failed (for tests). */
void redis_resolver_counts(redis_resolver *r, unsigned long *done, unsigned long *failed);

/* Gives up the caller's reference; a lookup still running keeps the state
 * alive and frees it when it ends. */
void redis_resolver_free(redis_resolver *r);

#endif
