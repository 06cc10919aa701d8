/*
 * redis_dispatch_internal.h - what the parts of the dispatcher thread
 * (redis_dispatch.c, redis_reader.c, redis_writer.c, redis_watcher.c) call
 * of each other.  All of it runs on the dispatcher thread; its state is
 * struct redis_jobs (redis_jobs_internal.h).  Design, threads and lock
 * rule: redis_jobs.h.
 */
#ifndef MECANUM_REDIS_DISPATCH_INTERNAL_H
#define MECANUM_REDIS_DISPATCH_INTERNAL_H

#include "redis_jobs_internal.h"

#define WRITE_WAIT_S 0.02 /* a computed point waits this long at most for others to be written with */
#define RETRY_S 0.2       /* after Redis refused a write-back (or went away) */

/* redis_dispatch.c */
void pause_s(redis_jobs *r, double s);

/* redis_reader.c */
size_t room(const redis_jobs *r);
rjob *next_to_read(redis_jobs *r, size_t room, size_t *share);
int took_from(redis_jobs *r, rjob *j, const redisReply *xread);
int claim_idle(redis_jobs *r);
int read_new(redis_jobs *r);
void resubmit_waiting(redis_jobs *r);
int await_submitted(redis_jobs *r);

/* redis_writer.c */
void untake(redis_jobs *r, rpoint *p);
int ack_only(redis_jobs *r, const rjob *j, const char *entry);
rpoint *take_done(redis_jobs *r);
rpoint *written_pop(redis_jobs *r);
int write_back(redis_jobs *r);

/* redis_watcher.c */
void rjob_free(rjob *j);
int fail_job(redis_jobs *r, rjob *j, const api_error *e);
void periodic(redis_jobs *r);

#endif
