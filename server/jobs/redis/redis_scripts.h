/*
 * redis_scripts.h - the names the server gives its keys in Redis, and the
 * Lua scripts it sends (EVAL), in one place.  What each key holds:
 * redis_jobs.h.  Each script's KEYS, ARGV and reply are written beside
 * its text in redis_scripts.c.
 */
#ifndef MECANUM_REDIS_SCRIPTS_H
#define MECANUM_REDIS_SCRIPTS_H

#define RK_PREFIX "mecanum:"
#define RK_JOBS RK_PREFIX "jobs"
#define RK_ACTIVE RK_PREFIX "active"
#define RK_SUBMITTED RK_PREFIX "submitted" /* stream: one entry per job whose points are all in */
#define RK_GROUP "workers"
#define RK_KEY_MAX 96 /* "mecanum:<what>:<id>" */

extern const char ADMIT_LUA[];
extern const char END_LUA[];
extern const char FORGET_LUA[];
extern const char CELLS_LUA[];
extern const char ACK_LUA[];
extern const char ACTIVE_LUA[];

#endif
