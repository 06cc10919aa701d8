/*
 * conn_guard.h - what libmicrohttpd 0.9.75 cannot bound by itself: how long
 * a connection may take to send its request headers, how slowly it may
 * upload or download, how many connections one address may hold, and who
 * makes room when the connection table is full.
 *
 * MHD's own limits: MHD_OPTION_CONNECTION_TIMEOUT is an idle timeout, reset
 * by every byte, so a client trickling one header byte per 29 s holds its
 * socket forever; MHD_OPTION_PER_IP_CONNECTION_LIMIT closes the socket at
 * accept without a reply; MHD_OPTION_CONNECTION_LIMIT then refuses everyone
 * once trickling sockets fill the table.  So: MHD_OPTION_NOTIFY_CONNECTION
 * gives each connection a conn_track (its socket context); the request's
 * callbacks report its phase and progress; a watchdog thread closes the
 * ones that break a rule by shutdown(2) of the socket, which MHD then sees
 * as a closed connection and cleans up as usual (MHD notifies CLOSED before
 * it closes the fd, and the track leaves our list there, so the fd we shut
 * down is always still MHD's).
 *
 * Rules (each counted in /metrics, mecanum_connections_closed_total):
 *   - header_timeout_s from accept until the request headers are in;
 *     idle_timeout_s for a kept-alive connection to start its next request.
 *   - While a body is being received (stored or discarded) and while a
 *     response is being sent: at least min_rate bytes/s over every
 *     rate_window_s (or the rest of the response, if less).  A slow reader
 *     of a 40 MB response is dropped, and its buffer freed, within one
 *     window of falling below the rate.  A response's progress is what
 *     left the socket (bytes handed to MHD minus the send queue, SIOCOUTQ),
 *     so a reader that stops with only the tail left, all of it already
 *     handed to MHD, is dropped too; and the rule goes on after the
 *     request completes until the send queue is empty (a reply small
 *     enough for the socket buffers, e.g. a gzip'd plotly, would else
 *     leave its slow reader holding the connection until the idle
 *     timeout).  Waiting for a simulation is no
 *     phase of the client's: no rule then.
 *   - per_address connections per peer address (peers inside
 *     --trusted-proxy exempt: their clients are told apart by the
 *     scheduler).  A connection over the cap gets a JSON 503
 *     too_many_connections when its headers arrive, then is closed.
 *   - When a new connection arrives and at most `reserve` places are left
 *     below max_connections, one connection is closed to make room, in any
 *     phase but waiting for its work: headers or a body trickled, a
 *     kept-alive connection idle, a response read slowly.  The one chosen
 *     is furthest behind min_rate since its phase began (min_rate x the
 *     phase's age minus the bytes moved; none are counted for headers, and
 *     a response owes at most its size), times the connections its address
 *     has open.  A client moving at least min_rate is never chosen; of two
 *     tricklers the older goes first; and a client alone on its address
 *     goes only after every address with n connections has none left more
 *     than 1/n as far behind.  A new connection whose address has others
 *     open and would hold at least as many as the chosen one's is closed
 *     itself instead (table_full): attackers reconnecting fast close their
 *     own new sockets, not each other's, nor a bystander's.
 *
 * Threads: conn_guard_notify and the conn_track_* calls run on MHD's
 * thread; the watchdog thread only reads tracks and shuts sockets down.
 * Lock rule: one mutex guards the list of tracks and the watchdog's window
 * fields; held while scanning, reading a socket's send queue (ioctl) and
 * calling shutdown(2), never while calling MHD or another module.  Lock order: a leaf.  Progress counters and
 * phases are atomics, written without the lock on MHD's thread.
 * Ownership: a track is allocated at MHD's STARTED and freed at CLOSED.
 */
#ifndef MECANUM_CONN_GUARD_H
#define MECANUM_CONN_GUARD_H

#include <microhttpd.h>
#include <stdatomic.h>
#include <stddef.h>

#include "client_addr.h"

typedef struct conn_guard conn_guard;
typedef struct conn_track conn_track;

typedef struct conn_guard_config {
    double header_timeout_s; /* accept -> headers in */
    double idle_timeout_s;   /* kept-alive: previous reply done -> headers in */
    double min_rate;         /* bytes/s while uploading or downloading; 0: no rule */
    double rate_window_s;
    unsigned per_address;    /* connections per peer address; 0: no cap */
    unsigned max_connections;
    const trusted_proxies *proxies; /* exempt from per_address */
} conn_guard_config;

/* Starts the watchdog.  Returns 0, -ENOMEM or a negated pthread error. */
int conn_guard_create(const conn_guard_config *cfg, conn_guard **out);
/* Stops the watchdog and frees (tracks must be gone: after MHD_stop_daemon). */
void conn_guard_destroy(conn_guard *g);

/* MHD_OPTION_NOTIFY_CONNECTION callback; cls is the guard. */
void conn_guard_notify(void *cls, struct MHD_Connection *c, void **socket_context,
                       enum MHD_ConnectionNotificationCode code);
/* Open connections now. */
size_t conn_guard_open(conn_guard *g);

/* The connection's track (NULL if it has none: out of memory at accept). */
conn_track *conn_track_of(struct MHD_Connection *c);
/* Headers are in.  Returns 1 if the connection is over the per-address cap. */
int conn_track_request_begun(conn_track *t);
/* The raw request target of the request line being read (strict_http.h):
 * kept from MHD's URI log callback until conn_track_target takes it, which
 * returns 0 if none was kept (or t is NULL). */
void conn_track_set_target(conn_track *t, size_t raw_len, int encoded_nul);
int conn_track_target(conn_track *t, size_t *raw_len, int *encoded_nul);
/* Body bytes received (stored or discarded). */
void conn_track_received(conn_track *t, size_t n);
/* The body is in; the request waits for its work (no rate rule).  While it
 * waits, the watchdog peeks at the socket every tick and, if the client has
 * closed it, sets *on_hangup to 1 (once; NULL: no watch), so the work for a
 * reply nobody will read stops.  The flag must stay valid until
 * conn_track_replied, conn_track_sending or conn_track_request_done, which
 * end the watch (a client that closes once it has its reply is not gone).
 * A peek cannot tell a half-close from a close (both are a FIN), so a client
 * that half-closes (shutdown(SHUT_WR)) after its request is taken for gone
 * and gets 499 instead of its result; libmicrohttpd itself serves such a
 * client while the request is suspended.  --cancel-on-hangup 0 turns the
 * watch off for them. */
void conn_track_waiting(conn_track *t, atomic_int *on_hangup);
/* A reply is being queued: the hang-up watch ends. */
void conn_track_replied(conn_track *t);
/* A response of `total` body bytes is queued. */
void conn_track_sending(conn_track *t, size_t total);
/* The response's bytes up to `pos` have been handed to MHD. */
void conn_track_sent(conn_track *t, size_t pos);
/* The request is complete; a kept-alive connection waits for the next. */
void conn_track_request_done(conn_track *t);

#endif
