/* conn_guard.c - see conn_guard.h. */
#include "conn_guard.h"

#include <errno.h>
#include <pthread.h>
#include <stdatomic.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>
#include <sys/ioctl.h>
#include <sys/socket.h>
#include <time.h>
#ifdef __linux__
#include <linux/sockios.h> /* SIOCOUTQ */
#endif

#include "base/lock_order.h"
#include "base/clock.h"
#include "base/thread_name.h"
#include "metrics.h"

/* How often the watchdog looks: a fraction of the shortest rule. */
#define TICK_MAX_S 0.25

/* One address in the eviction scan (evict_slowest): valid while gen is the
 * guard's current scan. */
typedef struct addr_slot {
    uint8_t bytes[16];
    unsigned gen, count;
} addr_slot;

typedef enum phase { PH_HEADERS, PH_RECEIVING, PH_WAITING, PH_SENDING, PH_IDLE } phase;

struct conn_track {
    conn_guard *g;
    int fd;
    client_addr peer;
    int over_cap;        /* MHD's thread only */
    size_t target_len;   /* the raw request target (strict_http.h), MHD's thread only */
    int target_nul, target_set;
    atomic_int phase;
    atomic_llong phase_us; /* when the phase began, clock_mono_s in microseconds */
    atomic_ullong progress; /* bytes received in PH_RECEIVING, position in PH_SENDING */
    atomic_ullong total;    /* response bytes in PH_SENDING */
    atomic_int draining;    /* PH_SENDING after the request completed: MHD has every
                             * byte, the socket's send queue does not yet */
    /* the watchdog's, under g->lock */
    int killed;
    double win_start;
    unsigned long long win_progress;
    int win_phase;
    atomic_int *on_hangup; /* set to 1 if the peer closes while the request waits;
                            * written by MHD's thread only, under g->lock */
    int hung_up;           /* the watchdog's, under g->lock */
    long long win_phase_us; /* phase_us of the transfer the window measures */
    addr_slot *slot;        /* the eviction scan's, under g->lock */
    conn_track *next, *prev;
};

struct conn_guard {
    conn_guard_config cfg;
    ms_mutex lock;
    pthread_cond_t wake;
    pthread_t thread;
    int stopping;
    size_t open;
    conn_track *head;
    addr_slot *slots; /* the eviction scan's address table, nslots a power of 2 */
    size_t nslots;
    unsigned scan;    /* the current scan's generation (slots of others are free) */
};

static long long now_us(void)
{
    return (long long)(clock_mono_s() * 1e6);
}

static void set_phase(conn_track *t, phase p)
{
    atomic_store_explicit(&t->draining, 0, memory_order_relaxed);
    atomic_store_explicit(&t->progress, 0, memory_order_relaxed);
    atomic_store_explicit(&t->phase_us, now_us(), memory_order_relaxed);
    atomic_store_explicit(&t->phase, (int)p, memory_order_release);
}

/* Under g->lock. */
static void kill_track(conn_track *t, metrics_conn_event why)
{
    if (t->killed)
        return;
    t->killed = 1;
    shutdown(t->fd, SHUT_RDWR);
    metrics_count_conn_event(why);
}

/*
 * Under g->lock: how far the transfer has got.  Receiving: the body bytes
 * read.  Sending: the bytes handed to MHD minus those still in the socket's
 * send queue (SIOCOUTQ: not yet acknowledged by the peer), so a reader that
 * stops once MHD has been given the whole response (its tail waiting in the
 * socket buffer, the response buffer and its reservation still held until
 * the last byte goes out) stops making progress too.  What MHD holds in its
 * own buffer (at most one block) counts as sent: a small leniency.
 */
static unsigned long long transfer_progress(const conn_track *t, int p)
{
    unsigned long long prog = atomic_load_explicit(&t->progress, memory_order_relaxed);
#ifdef SIOCOUTQ
    int unsent = 0;
    if (p == PH_SENDING && t->fd >= 0 && ioctl(t->fd, SIOCOUTQ, &unsent) == 0 && unsent > 0)
        prog = prog > (unsigned long long)unsent ? prog - (unsigned long long)unsent : 0;
#else
    (void)p;
#endif
    return prog;
}

/* Under g->lock: a drained reply's connection becomes idle.  MHD's thread
 * may start the next request meanwhile: the compare-and-swap leaves its
 * phase alone, and a phase_us stored here just before is harmless. */
static int drained(conn_track *t)
{
    int unsent = 0;
#ifdef SIOCOUTQ
    if (t->fd >= 0 && ioctl(t->fd, SIOCOUTQ, &unsent) != 0)
        unsent = 0;
#endif
    if (unsent > 0)
        return 0;
    atomic_store_explicit(&t->phase_us, now_us(), memory_order_relaxed);
    int sending = PH_SENDING;
    atomic_compare_exchange_strong_explicit(&t->phase, &sending, PH_IDLE, memory_order_acq_rel,
                                            memory_order_relaxed);
    return 1;
}

/* Under g->lock: the rate rule for one track in a transfer phase. */
static void check_rate(conn_guard *g, conn_track *t, int p, double now)
{
    unsigned long long prog = transfer_progress(t, p);
    long long began = atomic_load_explicit(&t->phase_us, memory_order_relaxed);
    /* A new transfer gets a new window: the phase changed, or it began again
     * (a second response on a kept-alive connection may start between two
     * ticks, in the same phase as the first, after an idle gap). */
    if (t->win_phase != p || t->win_phase_us != began) {
        t->win_phase = p;
        t->win_phase_us = began;
        t->win_start = now;
        t->win_progress = prog;
        return;
    }
    /* Bytes moving from MHD's buffer into the socket lower the estimate
     * above: progress never counts backwards within a transfer. */
    if (prog < t->win_progress)
        prog = t->win_progress;
    double span = now - t->win_start;
    if (span < g->cfg.rate_window_s)
        return;
    double need = g->cfg.min_rate * span;
    if (p == PH_SENDING) {
        unsigned long long total = atomic_load_explicit(&t->total, memory_order_relaxed);
        double left = total > t->win_progress ? (double)(total - t->win_progress) : 0;
        need = need < left ? need : left;
    }
    if ((double)(prog - t->win_progress) < need) {
        kill_track(t, p == PH_SENDING ? CONN_DROPPED_SLOW_DOWNLOAD : CONN_DROPPED_SLOW_UPLOAD);
        return;
    }
    t->win_start = now;
    t->win_progress = prog;
}

/* The peer has closed its end (or reset it): a peek reads end-of-file or
 * fails for a reason other than "nothing yet".  Never blocks, consumes
 * nothing (MHD reads the socket itself once the request is resumed). */
static int peer_closed(int fd)
{
    char c;
    const ssize_t n = recv(fd, &c, 1, MSG_PEEK | MSG_DONTWAIT);
    return n == 0 || (n < 0 && errno != EAGAIN && errno != EWOULDBLOCK && errno != EINTR);
}

/* Under g->lock: a waiting request whose client hung up stops its work. */
static void check_hangup(conn_track *t)
{
    if (t->on_hangup && !t->hung_up && t->fd >= 0 && peer_closed(t->fd)) {
        atomic_store(t->on_hangup, 1);
        t->hung_up = 1; /* once: a closed connection carries no next request */
        metrics_count_abandoned();
    }
}

static void check_all(conn_guard *g)
{
    const double now = clock_mono_s();
    for (conn_track *t = g->head; t; t = t->next) {
        if (t->killed)
            continue;
        int p = atomic_load_explicit(&t->phase, memory_order_acquire);
        double since = now - (double)atomic_load_explicit(&t->phase_us, memory_order_relaxed) * 1e-6;
        if (p == PH_HEADERS && since > g->cfg.header_timeout_s)
            kill_track(t, CONN_DROPPED_HEADERS);
        else if (p == PH_IDLE && since > g->cfg.idle_timeout_s)
            kill_track(t, CONN_DROPPED_IDLE);
        else if (p == PH_SENDING && atomic_load_explicit(&t->draining, memory_order_acquire) && drained(t))
            continue;
        else if ((p == PH_RECEIVING || p == PH_SENDING) && g->cfg.min_rate > 0)
            check_rate(g, t, p, now);
        else if (p == PH_WAITING)
            check_hangup(t);
    }
}

static void *watchdog(void *arg)
{
    thread_name_set("mecanum-watch");
    conn_guard *g = arg;
    double tick = g->cfg.header_timeout_s / 4;
    if (g->cfg.rate_window_s / 4 < tick)
        tick = g->cfg.rate_window_s / 4;
    if (tick > TICK_MAX_S)
        tick = TICK_MAX_S;
    ms_mutex_lock(&g->lock);
    while (!g->stopping) {
        struct timespec ts;
        clock_deadline_after_ms(&ts, (long)(tick * 1000));
        ms_cond_timedwait(&g->wake, &g->lock, &ts);
        if (!g->stopping)
            check_all(g);
    }
    ms_mutex_unlock(&g->lock);
    return NULL;
}

int conn_guard_create(const conn_guard_config *cfg, conn_guard **out)
{
    *out = NULL;
    conn_guard *g = calloc(1, sizeof *g);
    if (!g)
        return -ENOMEM;
    g->cfg = *cfg;
    g->nslots = 64;
    while (g->nslots < 2 * (size_t)cfg->max_connections)
        g->nslots *= 2;
    g->slots = calloc(g->nslots, sizeof *g->slots);
    if (!g->slots) {
        free(g);
        return -ENOMEM;
    }
    int rc = ms_mutex_init(&g->lock, LOCK_LEAF, "connection guard");
    if (rc == 0) {
        rc = clock_cond_init(&g->wake);
        if (rc == 0) {
            rc = pthread_create(&g->thread, NULL, watchdog, g);
            if (rc == 0) {
                *out = g;
                return 0;
            }
            pthread_cond_destroy(&g->wake);
        }
        ms_mutex_destroy(&g->lock);
    }
    free(g->slots);
    free(g);
    return -rc;
}

void conn_guard_destroy(conn_guard *g)
{
    if (!g)
        return;
    ms_mutex_lock(&g->lock);
    g->stopping = 1;
    pthread_cond_signal(&g->wake);
    ms_mutex_unlock(&g->lock);
    pthread_join(g->thread, NULL);
    while (g->head) { /* only if MHD never notified CLOSED */
        conn_track *t = g->head;
        g->head = t->next;
        free(t);
    }
    pthread_cond_destroy(&g->wake);
    ms_mutex_destroy(&g->lock);
    free(g->slots);
    free(g);
}

/*
 * Under g->lock: how far t is behind a client keeping up --min-rate (1 B/s
 * when there is no rule) since its phase began, in bytes: the rate times
 * the phase's age, minus the bytes it moved (body bytes received, response
 * bytes that left the socket; nothing is counted while headers arrive).  A
 * response owes no more than its size.  Negative: ahead of the rate.
 * Waiting for its work is the server's phase, not the client's: never
 * behind.
 */
static double progress_deficit(const conn_guard *g, const conn_track *t, double now)
{
    const int p = atomic_load_explicit(&t->phase, memory_order_acquire);
    if (p == PH_WAITING)
        return -1;
    const double rate = g->cfg.min_rate > 1 ? g->cfg.min_rate : 1;
    const double age = now - (double)atomic_load_explicit(&t->phase_us, memory_order_relaxed) * 1e-6;
    double owed = rate * age;
    if (p == PH_SENDING) {
        const double total = (double)atomic_load_explicit(&t->total, memory_order_relaxed);
        owed = owed < total ? owed : total;
    }
    const double moved = p == PH_RECEIVING || p == PH_SENDING ? (double)transfer_progress(t, p) : 0;
    return owed - moved;
}

/* Under g->lock: the slot of `bytes` in the eviction scan's address
 * table, made current (count 0) if it belonged to an earlier scan; NULL if
 * the table is full (more open connections than it was sized for). */
static addr_slot *addr_slot_of(conn_guard *g, const uint8_t bytes[16])
{
    uint32_t h = 2166136261u; /* FNV-1a */
    for (int i = 0; i < 16; i++)
        h = (h ^ bytes[i]) * 16777619u;
    for (size_t k = 0; k < g->nslots; k++) {
        addr_slot *a = &g->slots[(h + k) & (g->nslots - 1)];
        if (a->gen != g->scan) {
            a->gen = g->scan;
            a->count = 0;
            memcpy(a->bytes, bytes, 16);
            return a;
        }
        if (memcmp(a->bytes, bytes, 16) == 0)
            return a;
    }
    return NULL;
}

/*
 * Under g->lock, for the new connection `fresh` (not yet in the list):
 * closes the connection with the highest deficit times the number of
 * connections its address has open, in any phase but waiting for its work
 * (a table full of trickled bodies is no better than one full of trickled
 * headers).  One that keeps up with the rate is spared; of two equally
 * behind, the one whose address holds more goes first, so a client alone
 * on its address is the last to go.  But if fresh's address has others
 * open and, with fresh, holds at least as many as that one's, fresh is
 * closed instead: attackers reconnecting close themselves, not each other,
 * and make no churn for everyone else.
 */
static void evict_slowest(conn_guard *g, conn_track *fresh)
{
    const double now = clock_mono_s();
    if (++g->scan == 0) /* wrapped: no slot may look current */
        memset(g->slots, 0, g->nslots * sizeof *g->slots), g->scan = 1;
    for (conn_track *t = g->head; t; t = t->next) {
        t->slot = t->killed ? NULL : addr_slot_of(g, t->peer.bytes);
        if (t->slot)
            t->slot->count++;
    }
    conn_track *worst = NULL;
    double worst_score = 0;
    for (conn_track *t = g->head; t; t = t->next) {
        if (t->killed)
            continue;
        const double score = progress_deficit(g, t, now) * (t->slot ? t->slot->count : 1);
        if (score > worst_score) {
            worst = t;
            worst_score = score;
        }
    }
    if (!worst)
        return;
    const addr_slot *mine = addr_slot_of(g, fresh->peer.bytes);
    const unsigned theirs = worst->slot ? worst->slot->count : 1;
    if (mine && mine->count > 0 && mine->count + 1 >= theirs)
        kill_track(fresh, CONN_REFUSED_FULL);
    else
        kill_track(worst, CONN_EVICTED);
}

/* Under g->lock: connections from t's address, t included. */
static unsigned count_from(conn_guard *g, const conn_track *t)
{
    unsigned n = 0;
    for (conn_track *o = g->head; o; o = o->next)
        n += !o->killed && memcmp(o->peer.bytes, t->peer.bytes, sizeof t->peer.bytes) == 0;
    return n;
}

static void on_started(conn_guard *g, struct MHD_Connection *c, void **socket_context)
{
    conn_track *t = calloc(1, sizeof *t);
    if (!t)
        return; /* unguarded, but served */
    t->g = g;
    const union MHD_ConnectionInfo *fd = MHD_get_connection_info(c, MHD_CONNECTION_INFO_CONNECTION_FD);
    const union MHD_ConnectionInfo *ad = MHD_get_connection_info(c, MHD_CONNECTION_INFO_CLIENT_ADDRESS);
    t->fd = fd ? (int)fd->connect_fd : -1;
    client_addr_from_sockaddr(ad ? ad->client_addr : NULL, &t->peer);
    set_phase(t, PH_HEADERS);
    ms_mutex_lock(&g->lock);
    const unsigned reserve = g->cfg.max_connections / 16 > 8 ? g->cfg.max_connections / 16 : 8;
    if (g->open + reserve >= g->cfg.max_connections)
        evict_slowest(g, t);
    t->next = g->head;
    if (g->head)
        g->head->prev = t;
    g->head = t;
    g->open++;
    if (g->cfg.per_address && !trusted_proxies_contain(g->cfg.proxies, t->peer.bytes))
        t->over_cap = count_from(g, t) > g->cfg.per_address;
    ms_mutex_unlock(&g->lock);
    *socket_context = t;
}

static void on_closed(conn_guard *g, void **socket_context)
{
    conn_track *t = *socket_context;
    if (!t)
        return;
    *socket_context = NULL;
    ms_mutex_lock(&g->lock);
    if (t->prev)
        t->prev->next = t->next;
    else
        g->head = t->next;
    if (t->next)
        t->next->prev = t->prev;
    g->open--;
    ms_mutex_unlock(&g->lock);
    free(t);
}

void conn_guard_notify(void *cls, struct MHD_Connection *c, void **socket_context,
                       enum MHD_ConnectionNotificationCode code)
{
    if (code == MHD_CONNECTION_NOTIFY_STARTED)
        on_started(cls, c, socket_context);
    else if (code == MHD_CONNECTION_NOTIFY_CLOSED)
        on_closed(cls, socket_context);
}

size_t conn_guard_open(conn_guard *g)
{
    ms_mutex_lock(&g->lock);
    size_t n = g->open;
    ms_mutex_unlock(&g->lock);
    return n;
}

conn_track *conn_track_of(struct MHD_Connection *c)
{
    const union MHD_ConnectionInfo *i = MHD_get_connection_info(c, MHD_CONNECTION_INFO_SOCKET_CONTEXT);
    return i ? i->socket_context : NULL;
}

int conn_track_request_begun(conn_track *t)
{
    if (!t)
        return 0;
    set_phase(t, PH_RECEIVING);
    return t->over_cap;
}

void conn_track_set_target(conn_track *t, size_t raw_len, int encoded_nul)
{
    if (!t)
        return;
    t->target_len = raw_len;
    t->target_nul = encoded_nul;
    t->target_set = 1;
}

int conn_track_target(conn_track *t, size_t *raw_len, int *encoded_nul)
{
    if (!t || !t->target_set)
        return 0;
    t->target_set = 0;
    *raw_len = t->target_len;
    *encoded_nul = t->target_nul;
    return 1;
}

void conn_track_received(conn_track *t, size_t n)
{
    if (t)
        atomic_fetch_add_explicit(&t->progress, n, memory_order_relaxed);
}

/* MHD's thread is the only writer of on_hangup, so it may read it unlocked. */
static void set_on_hangup(conn_track *t, atomic_int *flag)
{
    if (t->on_hangup == flag)
        return;
    ms_mutex_lock(&t->g->lock);
    t->on_hangup = flag;
    ms_mutex_unlock(&t->g->lock);
}

void conn_track_waiting(conn_track *t, atomic_int *on_hangup)
{
    if (t && atomic_load_explicit(&t->phase, memory_order_relaxed) == PH_RECEIVING) {
        set_phase(t, PH_WAITING);
        set_on_hangup(t, on_hangup);
    }
}

void conn_track_replied(conn_track *t)
{
    if (t)
        set_on_hangup(t, NULL);
}

void conn_track_sending(conn_track *t, size_t total)
{
    if (!t)
        return;
    atomic_store_explicit(&t->total, total, memory_order_relaxed); /* reply_queue ends the hang-up watch */
    set_phase(t, PH_SENDING);
}

void conn_track_sent(conn_track *t, size_t pos)
{
    if (t)
        atomic_store_explicit(&t->progress, pos, memory_order_relaxed);
}

void conn_track_request_done(conn_track *t)
{
    if (!t)
        return;
    set_on_hangup(t, NULL); /* the flag's owner is about to be freed */
    if (atomic_load_explicit(&t->phase, memory_order_relaxed) == PH_SENDING) {
        /* the reply's tail may still sit in the socket: the rate rule goes on
         * until the peer has taken it (drained()), then the connection idles */
        atomic_store_explicit(&t->draining, 1, memory_order_release);
        return;
    }
    set_phase(t, PH_IDLE);
}
