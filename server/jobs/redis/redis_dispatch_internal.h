/*
 * redis_dispatch_internal.h - what the four parts of the dispatcher thread
 * call of each other:
 *   redis_dispatch.c  the thread's loop, its waits and its stop;
 *   redis_reader.c    points read from the job streams, handed to the pool;
 *   redis_writer.c    computed points written back, acknowledged, let go;
 *   redis_watcher.c   the job cache and the periodic work.
 * All of it runs on the dispatcher thread, on its connection `disp`, and
 * keeps its state in struct redis_jobs (redis_jobs_internal.h).  Design,
 * threads and lock rule: redis_jobs.h.
 */
#ifndef MECANUM_REDIS_DISPATCH_INTERNAL_H
#define MECANUM_REDIS_DISPATCH_INTERNAL_H

#include "redis_jobs_internal.h"

#define WRITE_WAIT_S 0.02 /* a computed point waits this long at most for others to be written with */
#define RETRY_S 0.2       /* after Redis refused a write-back (or went away) */

/* ---- redis_dispatch.c ---- */

/* Sleeps `s`, waking early only to stop. */
void redis_dispatch_pause(redis_jobs *r, double s);

/* ---- redis_reader.c ---- */

/* Points the window can still take. */
size_t redis_window_room(const redis_jobs *r);
/* The queued job whose turn it is to be read and its share of `room`;
 * NULL if none has unread points. */
rjob *redis_next_to_read(redis_jobs *r, size_t room, size_t *share);
/* Takes the entries an XREADGROUP of j's stream returned.  Count or -ENOTCONN. */
int redis_take_read_reply(redis_jobs *r, rjob *j, const redisReply *xread);
/* New points from the queued jobs in turn.  Count or -ENOTCONN. */
int redis_read_new(redis_jobs *r);
/* Takes over points idle past claim_after_s (XAUTOCLAIM).  0 or -ENOTCONN. */
int redis_claim_idle(redis_jobs *r);
/* Offers the pool again the points it refused. */
void redis_resubmit_waiting(redis_jobs *r);
/* Holding nothing: waits in Redis for a job submitted anywhere.  0 or -ENOTCONN. */
int redis_await_submitted(redis_jobs *r);

/* ---- redis_writer.c ---- */

/* Settles the points back from the pool and writes those due.  0, or -1:
 * Redis could not be told, wait RETRY_S. */
int redis_write_back(redis_jobs *r);
/* Acknowledges and deletes one entry of j's stream, nothing written.  0 or -ENOTCONN. */
int redis_entry_ack(redis_jobs *r, const rjob *j, const char *entry);
/* Lets a point go (its entry stays as Redis has it) and frees it. */
void redis_point_release(redis_jobs *r, rpoint *p);
/* On stop: the points held here and not written handed back to the other
 * replicas at once (a new entry each, no delivery counted). */
void redis_hand_back(redis_jobs *r);
/* On stop: every point held here let go (after redis_hand_back). */
void redis_release_unwritten(redis_jobs *r);

/* ---- redis_watcher.c ---- */

/* The periodic work, each part when due: the active set, the heartbeat, claims. */
void redis_watch(redis_jobs *r);
/* Ends j failed in Redis and stops its points here.  0 or -ENOTCONN. */
int redis_job_fail(redis_jobs *r, rjob *j, const api_error *e);
/* On stop: every cached job freed. */
void redis_cache_clear(redis_jobs *r);

#endif
