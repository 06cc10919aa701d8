/*
 * redis_scripts.h - the names of the server's keys in Redis, and the Lua
 * scripts it sends (EVAL), in one place.  What each key holds:
 * redis_jobs.h.  Each script's KEYS, ARGV and reply are written above its
 * text in redis_scripts.c.  Besides their KEYS, the scripts touch keys
 * whose names they build (the active set, a client's set, job:<id>): one
 * Redis, not Redis Cluster.
 */
#ifndef MECANUM_REDIS_SCRIPTS_H
#define MECANUM_REDIS_SCRIPTS_H

#define RK_PREFIX "mecanum:"
#define RK_JOBS RK_PREFIX "jobs"
#define RK_ACTIVE RK_PREFIX "active"
#define RK_SUBMITTED RK_PREFIX "submitted" /* stream: one entry per job whose points are all in */
#define RK_GROUP "workers"
#define RK_KEY_MAX 96 /* "mecanum:<what>:<id>" */

extern const char ADMIT_LUA[];  /* a staged job published, against the caps */
extern const char DROP_LUA[];   /* every key of a job whose submission failed deleted */
extern const char REQUEUE_LUA[]; /* a stopping replica's points handed back */
extern const char END_LUA[];    /* a queued job failed or cancelled */
extern const char SPOIL_LUA[];  /* a done job whose cells were tampered with failed */
extern const char FORGET_LUA[]; /* an ended job deleted */
extern const char CELLS_LUA[];  /* computed points written and acknowledged, the next read */
extern const char ACK_LUA[];    /* a stream entry dropped unwritten */
extern const char ACTIVE_LUA[]; /* the queued jobs, and those whose points are lost */

#endif
