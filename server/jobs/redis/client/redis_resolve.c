/* redis_resolve.c - see redis_resolve.h. */
#define _GNU_SOURCE /* EAI_ADDRFAMILY, EAI_NODATA */
#include "redis_resolve.h"

#include <arpa/inet.h>
#include <errno.h>
#include <netdb.h>
#include <netinet/in.h>
#include <pthread.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/socket.h>

#include "base/clock.h"
#include "base/lock_order.h"

struct redis_resolver {
    char host[256];
    ms_mutex lock; /* guards everything below */
    int refs;             /* the owner's, and a running lookup's */
    int running;
    double started;       /* clock_mono_s() of the last lookup's start */
    char addr[INET6_ADDRSTRLEN]; /* "" until a lookup succeeds */
    int last_failed;      /* for logging a change only */
    unsigned long done, failed;
};

/* The first address of host as a numeric string, IPv4 first as hiredis
 * itself resolves (a "localhost" that lists ::1 first still reaches a
 * Redis bound to 127.0.0.1): 0, or getaddrinfo's code. */
static int lookup(const char *host, char *out, size_t cap)
{
    struct addrinfo hints, *res = NULL;
    memset(&hints, 0, sizeof hints);
    hints.ai_family = AF_INET;
    hints.ai_socktype = SOCK_STREAM;
    int rc = getaddrinfo(host, NULL, &hints, &res);
    if (rc == EAI_NONAME || rc == EAI_ADDRFAMILY || rc == EAI_NODATA) {
        hints.ai_family = AF_INET6;
        rc = getaddrinfo(host, NULL, &hints, &res);
    }
    if (rc != 0)
        return rc;
    rc = getnameinfo(res->ai_addr, res->ai_addrlen, out, (socklen_t)cap, NULL, 0, NI_NUMERICHOST);
    freeaddrinfo(res);
    return rc;
}

/* Drops one reference, under r->lock; frees r at zero (then unlocks it). */
static void unref_locked(redis_resolver *r)
{
    const int left = --r->refs;
    ms_mutex_unlock(&r->lock);
    if (left == 0) {
        ms_mutex_destroy(&r->lock);
        free(r);
    }
}

static void *lookup_main(void *arg)
{
    redis_resolver *r = arg;
    char addr[INET6_ADDRSTRLEN] = "";
    const int rc = lookup(r->host, addr, sizeof addr); /* r->host is never written after creation */
    ms_mutex_lock(&r->lock);
    r->running = 0;
    r->done++;
    if (rc == 0) {
        if (r->last_failed || strcmp(addr, r->addr) != 0)
            fprintf(stderr, "mecanum-server: redis: %s is %s\n", r->host, addr);
        snprintf(r->addr, sizeof r->addr, "%s", addr);
    } else {
        r->failed++;
        if (!r->last_failed)
            fprintf(stderr, "mecanum-server: redis: cannot look up %s: %s%s\n", r->host, gai_strerror(rc),
                    r->addr[0] ? "; keeping the address it had" : "");
    }
    r->last_failed = rc != 0;
    unref_locked(r);
    return NULL;
}

static int is_numeric(const char *host)
{
    unsigned char buf[sizeof(struct in6_addr)];
    return inet_pton(AF_INET, host, buf) == 1 || inet_pton(AF_INET6, host, buf) == 1;
}

int redis_resolver_new(const char *host, redis_resolver **out)
{
    *out = NULL;
    if (strlen(host) >= sizeof((redis_resolver *)0)->host)
        return -ENAMETOOLONG;
    redis_resolver *r = calloc(1, sizeof *r);
    if (!r)
        return -ENOMEM;
    snprintf(r->host, sizeof r->host, "%s", host);
    if (is_numeric(host))
        snprintf(r->addr, sizeof r->addr, "%s", host);
    const int rc = ms_mutex_init(&r->lock, LOCK_REDIS_RESOLVER, "redis resolver");
    if (rc != 0) {
        free(r);
        return -rc;
    }
    r->refs = 1;
    *out = r;
    return 0;
}

int redis_resolver_addr(redis_resolver *r, char *out, size_t cap)
{
    ms_mutex_lock(&r->lock);
    const int have = r->addr[0] != '\0';
    snprintf(out, cap, "%s", r->addr);
    ms_mutex_unlock(&r->lock);
    return have;
}

int redis_resolver_refresh(redis_resolver *r, double min_gap_s)
{
    if (is_numeric(r->host))
        return 0;
    const double now = clock_mono_s();
    ms_mutex_lock(&r->lock);
    if (r->running || (r->done > 0 && now - r->started < min_gap_s)) {
        ms_mutex_unlock(&r->lock);
        return 0;
    }
    pthread_t t;
    r->refs++; /* the lookup's; it drops it under the lock */
    if (pthread_create(&t, NULL, lookup_main, r) != 0) {
        r->refs--; /* tried again on the next refresh */
        ms_mutex_unlock(&r->lock);
        return 0;
    }
    pthread_detach(t);
    r->running = 1;
    r->started = now;
    ms_mutex_unlock(&r->lock);
    return 1;
}

void redis_resolver_counts(redis_resolver *r, unsigned long *done, unsigned long *failed)
{
    ms_mutex_lock(&r->lock);
    *done = r->done;
    *failed = r->failed;
    ms_mutex_unlock(&r->lock);
}

void redis_resolver_free(redis_resolver *r)
{
    if (!r)
        return;
    ms_mutex_lock(&r->lock);
    unref_locked(r);
}
