/*
 * config.h - mecanum-server settings from flags and environment variables.
 *
 * Each setting has a flag and a variable (--port / MECANUM_PORT, ...); a
 * flag wins over the variable, the variable over the default.  `--help`
 * prints them all with their defaults (config_usage).
 */
#ifndef MECANUM_CONFIG_H
#define MECANUM_CONFIG_H

#include <stdio.h>

#include "api/request.h"
#include "client_addr.h"
#include "jobs/redis/client/redis_url.h"

/* warm_cache before config_load derives it: a quarter of the memory
 * budget over the workers, at most WARM_CACHE_DEFAULT_MAX. */
#define WARM_CACHE_AUTO ((size_t)-1)
#define WARM_CACHE_DEFAULT_MAX ((size_t)64 << 20)

typedef struct server_config {
    int port;               /* 0: ephemeral */
    char bind[64];          /* IPv4 address */
    unsigned workers, queue;
    char static_dir[4096];
    char presets_dir[4096]; /* scenario files, read on every GET /api/v1/presets */
    size_t max_body;
    api_limits limits;      /* max_samples, max_t_end, deadline_s, ... */
    unsigned connection_timeout_s;
    unsigned max_connections, per_ip_limit; /* 0: no per-IP limit */
    double header_timeout_s, min_rate, rate_window_s; /* conn_guard.h */
    char trusted_proxy[512]; /* --trusted-proxy as given; empty: none */
    trusted_proxies proxies; /* parsed from trusted_proxy by config_load */
    char cors_origin[256];  /* empty: no CORS headers */
    char served_by[128];    /* X-Served-By value */
    char port_file[4096];   /* if set, the bound port is written here */
    double grace_s;         /* shutdown: how long in-flight work may finish */
    size_t sweep_sync_points; /* larger sweeps run as jobs (202) */
    size_t max_sweep_points;
    unsigned max_sweeps;    /* sweeps queued or running at once */
    unsigned max_jobs;      /* asynchronous job records kept */
    double job_ttl_s;       /* a finished job's result is kept this long */
    double job_deadline_s;  /* wall-clock limit of an asynchronous sweep */
    unsigned client_queue;  /* requests one client may have waiting */
    unsigned client_sweeps; /* sweeps one client may have queued or running */
    unsigned live_sessions, client_live_sessions; /* endpoints/live_session.h */
    size_t memory_budget;   /* bytes requests may hold at once (budget.h); 0 in
                               flags/env: budget_default_bytes() */
    size_t warm_cache;      /* bytes each worker keeps warm (sched/warm_cache.h) */
    char redis[1024];       /* --redis URL as given; empty: jobs in memory */
    redis_url redis_url;    /* parsed from redis by config_load */
    char redis_password_file[1024]; /* --redis-password-file: its content is the AUTH password */
    double redis_claim_after_s; /* a replica's pending point idle this long is taken over */
    int quiet;
    unsigned api_gzip; /* 1: gzip API replies for clients that accept it */
    unsigned cancel_on_hangup; /* 1: a client's hang-up stops its request's work (conn_guard.h) */
    unsigned preempt;  /* 1: pool_yield may run others' work in place of a paused item (pool.h) */
} server_config;

/*
 * Fills *c from defaults, the environment, then argv.  Returns 0; 1 when
 * --help was printed to `out`; -EINVAL with a message on `err` for a bad
 * flag or value.
 */
int config_load(server_config *c, int argc, char **argv, FILE *out, FILE *err);

#endif
