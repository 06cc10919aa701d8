/* live_session.c - see live_session.h for the rules, the lock and ownership. */
#include "live_session.h"

#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "base/lock_order.h"
#include "model/invariant.h"

#define BUCKETS 256

struct live_session {
    char client[FQ_KEY_MAX + 1], name[LIVE_NAME_MAX + 1];
    live_link *current, *holder; /* see live_session.h */
    int running;                 /* its requests between first start and finish */
    struct live_session *next;   /* in its bucket */
};

struct live_sessions {
    ms_mutex lock;
    struct live_session *buckets[BUCKETS];
    size_t count, per_client, total;
    atomic_ullong requests, superseded_queued, superseded_running, refused;
    atomic_int running_max, running_now;
};

live_sessions *live_sessions_create(size_t per_client, size_t total)
{
    live_sessions *t = calloc(1, sizeof *t);
    if (!t)
        return NULL;
    if (ms_mutex_init(&t->lock, LOCK_LIVE, "live sessions") != 0) {
        free(t);
        return NULL;
    }
    t->per_client = per_client ? per_client : 1;
    t->total = total ? total : 1;
    return t;
}

void live_sessions_destroy(live_sessions *t)
{
    if (!t)
        return;
    MS_INVARIANT(t->count == 0); /* every request was answered before the stop */
    ms_mutex_destroy(&t->lock);
    free(t);
}

int live_name_valid(const char *v)
{
    size_t n = 0;
    for (; v[n]; n++) {
        const char c = v[n];
        if (n >= LIVE_NAME_MAX || !((c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') ||
                                    c == '_' || c == '-'))
            return 0;
    }
    return n > 0;
}

/* FNV-1a over the client, a separator and the name. */
static size_t bucket_of(const char *client, const char *name)
{
    unsigned h = 2166136261u;
    for (const char *p = client; *p; p++)
        h = (h ^ (unsigned char)*p) * 16777619u;
    h = (h ^ 0xffu) * 16777619u;
    for (const char *p = name; *p; p++)
        h = (h ^ (unsigned char)*p) * 16777619u;
    return h % BUCKETS;
}

/* Lock held. */
static struct live_session *find(live_sessions *t, const char *client, const char *name)
{
    for (struct live_session *s = t->buckets[bucket_of(client, name)]; s; s = s->next)
        if (strcmp(s->client, client) == 0 && strcmp(s->name, name) == 0)
            return s;
    return NULL;
}

/* Lock held: sessions of `client`, O(sessions); only when one would open. */
static size_t sessions_of(const live_sessions *t, const char *client)
{
    size_t n = 0;
    for (size_t b = 0; b < BUCKETS; b++)
        for (const struct live_session *s = t->buckets[b]; s; s = s->next)
            n += strcmp(s->client, client) == 0;
    return n;
}

/* Lock held: a new session, or NULL when a cap is reached or out of memory. */
static struct live_session *open_session(live_sessions *t, const char *client, const char *name)
{
    if (t->count >= t->total || sessions_of(t, client) >= t->per_client)
        return NULL;
    struct live_session *s = calloc(1, sizeof *s);
    if (!s)
        return NULL;
    snprintf(s->client, sizeof s->client, "%s", client);
    snprintf(s->name, sizeof s->name, "%s", name);
    const size_t b = bucket_of(s->client, s->name);
    s->next = t->buckets[b];
    t->buckets[b] = s;
    t->count++;
    return s;
}

/* Lock held: frees s once no request is left in it. */
static void close_if_idle(live_sessions *t, struct live_session *s)
{
    if (s->current || s->holder)
        return;
    MS_INVARIANT(s->running == 0);
    struct live_session **link = &t->buckets[bucket_of(s->client, s->name)];
    while (*link != s)
        link = &(*link)->next;
    *link = s->next;
    t->count--;
    free(s);
}

/* Lock held: prev, the session's current request, is superseded and out
 * of the pool now: detached, to be answered at once (phase "queued"). */
static live_link *drop(live_sessions *t, struct live_session *s, live_link *prev)
{
    if (prev == s->holder)
        s->holder = NULL;
    prev->session = NULL;
    atomic_fetch_add(&t->superseded_queued, 1);
    return prev;
}

/*
 * Lock held: link supersedes prev, the session's current request.  A
 * parked prev is dropped.  A prev still waiting in the fair queue gives
 * link its place there (pool_replace_waiting: the session keeps its turn,
 * so a student sending faster than the queue drains is still served), or,
 * if the pool refuses link, is withdrawn.  A prev that left the queue
 * stops at its next solver check and stays the holder.  Returns 1 if link
 * is in the pool, 0 if not yet, or the pool's refusal of link.
 */
static int supersede(live_sessions *t, struct live_session *s, live_link *prev, live_link *link,
                     live_link **superseded)
{
    atomic_store(&prev->superseded, 1);
    atomic_store(prev->cancel, 1);
    s->current = NULL;
    if (prev != s->holder) {
        *superseded = drop(t, s, prev);
        return 0;
    }
    const int rc = pool_replace_waiting(link->pool, prev->items[0], &link->opts, link->items, link->n);
    if (rc == 1) {
        *superseded = drop(t, s, prev);
        s->holder = link;
        return 1;
    }
    if (rc < 0 && pool_withdraw(prev->pool, prev->client, prev->items[0])) {
        *superseded = drop(t, s, prev);
        return rc;
    }
    atomic_fetch_add(&t->superseded_running, 1);
    return 0;
}

int live_arrive(live_sessions *t, const char *name, live_link *link, live_link **superseded)
{
    *superseded = NULL;
    link->opts.client = link->client;
    link->session = NULL;
    link->counted = 0;
    atomic_store(&link->superseded, 0);
    atomic_fetch_add(&t->requests, 1);
    ms_mutex_lock(&t->lock);
    struct live_session *s = find(t, link->client, name);
    if (!s)
        s = open_session(t, link->client, name);
    if (!s) {
        ms_mutex_unlock(&t->lock);
        atomic_fetch_add(&t->refused, 1);
        return -EUSERS;
    }
    int rc = s->current ? supersede(t, s, s->current, link, superseded) : 0;
    if (rc == 0 && !s->holder) {
        rc = pool_submit_fair(link->pool, &link->opts, link->items, link->n);
        if (rc == 0) {
            s->holder = link;
            rc = 1;
        }
    }
    if (rc >= 0) { /* 1: in the pool; 0: parked behind the holder */
        s->current = link;
        link->session = s;
    } else {
        close_if_idle(t, s);
    }
    ms_mutex_unlock(&t->lock);
    return rc;
}

void live_started(live_sessions *t, live_link *link)
{
    ms_mutex_lock(&t->lock);
    struct live_session *s = link->session;
    if (s && !link->counted) {
        link->counted = 1;
        atomic_fetch_add(&t->running_now, 1);
        if (++s->running > atomic_load(&t->running_max))
            atomic_store(&t->running_max, s->running);
    }
    ms_mutex_unlock(&t->lock);
}

live_link *live_finished(live_sessions *t, live_link *link, int *rc)
{
    ms_mutex_lock(&t->lock);
    struct live_session *s = link->session;
    live_link *failed = NULL;
    if (s) {
        if (link->counted) {
            s->running--;
            atomic_fetch_sub(&t->running_now, 1);
        }
        link->counted = 0;
        if (s->holder == link)
            s->holder = NULL;
        if (s->current == link)
            s->current = NULL;
        link->session = NULL;
        live_link *next = s->holder ? NULL : s->current;
        if (next) { /* parked behind this one: its turn */
            *rc = pool_submit_fair(next->pool, &next->opts, next->items, next->n);
            if (*rc == 0) {
                s->holder = next;
            } else {
                s->current = NULL;
                next->session = NULL;
                failed = next;
            }
        }
        close_if_idle(t, s);
    }
    ms_mutex_unlock(&t->lock);
    return failed;
}

void live_metrics_write(outbuf *b, live_sessions *t)
{
    ms_mutex_lock(&t->lock);
    const size_t sessions = t->count;
    ms_mutex_unlock(&t->lock);
    outbuf_printf(b,
                  "# HELP mecanum_live_requests_total Requests that came with an X-Live-Session header.\n"
                  "# TYPE mecanum_live_requests_total counter\nmecanum_live_requests_total %llu\n"
                  "# HELP mecanum_live_superseded_total Live requests answered 409 superseded by a newer one of "
                  "their session: queued (out of the queue at once) or running (stopped at its next solver check).\n"
                  "# TYPE mecanum_live_superseded_total counter\n"
                  "mecanum_live_superseded_total{phase=\"queued\"} %llu\n"
                  "mecanum_live_superseded_total{phase=\"running\"} %llu\n"
                  "# HELP mecanum_live_running_max The most requests one live session has had running at once.\n"
                  "# TYPE mecanum_live_running_max gauge\nmecanum_live_running_max %d\n"
                  "# HELP mecanum_live_running Live requests running now (first model started, not finished).\n"
                  "# TYPE mecanum_live_running gauge\nmecanum_live_running %d\n"
                  "# HELP mecanum_live_sessions Live sessions with a request queued, waiting or running.\n"
                  "# TYPE mecanum_live_sessions gauge\nmecanum_live_sessions %zu\n"
                  "# HELP mecanum_live_refused_total Live requests refused: their client had as many sessions "
                  "open as allowed, or the server did.\n"
                  "# TYPE mecanum_live_refused_total counter\nmecanum_live_refused_total %llu\n",
                  atomic_load(&t->requests), atomic_load(&t->superseded_queued), atomic_load(&t->superseded_running),
                  atomic_load(&t->running_max), atomic_load(&t->running_now), sessions, atomic_load(&t->refused));
}
