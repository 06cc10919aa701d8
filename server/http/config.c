/* config.c - see config.h. */
#include "config.h"

#include "api/catalog.h"

#include <errno.h>
#include <limits.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "sched/budget.h"

typedef enum { T_INT, T_UINT, T_SIZE, T_DOUBLE, T_STRING, T_FLAG } opt_type;

typedef struct opt {
    const char *flag, *env, *help;
    opt_type type;
    size_t offset, size; /* for strings: buffer size */
    double lo, hi;
} opt;

#define OFF(f) offsetof(server_config, f)
static const opt opts[] = {
    {"--port", "MECANUM_PORT", "TCP port (0: any free port)", T_INT, OFF(port), 0, 0, 65535},
    {"--bind", "MECANUM_BIND", "IPv4 address to listen on", T_STRING, OFF(bind), sizeof(((server_config *)0)->bind), 0, 0},
    {"--workers", "MECANUM_WORKERS", "simulation threads (default: number of CPUs)", T_UINT, OFF(workers), 0, 1, 1024},
    {"--queue", "MECANUM_QUEUE", "models waiting for a worker, all clients (at least 3)", T_UINT, OFF(queue), 0, 1, 1 << 20},
    {"--static", "MECANUM_STATIC", "directory of the page", T_STRING, OFF(static_dir), sizeof(((server_config *)0)->static_dir), 0, 0},
    {"--presets", "MECANUM_PRESETS", "directory of the scenario files (*.json)", T_STRING, OFF(presets_dir), sizeof(((server_config *)0)->presets_dir), 0, 0},
    {"--max-body", "MECANUM_MAX_BODY", "largest request body, bytes", T_SIZE, OFF(max_body), 0, 64, 1 << 30},
    {"--max-samples", "MECANUM_MAX_SAMPLES", "largest `samples`", T_SIZE, OFF(limits.max_samples), 0, 2, 10000000},
    {"--max-t-end", "MECANUM_MAX_T_END", "largest `t_end`, seconds", T_DOUBLE, OFF(limits.max_t_end), 0, 1e-6, 1e9},
    {"--deadline", "MECANUM_DEADLINE", "wall-clock limit per simulation, seconds", T_DOUBLE, OFF(limits.deadline_s), 0, 0.001, 86400},
    {"--connection-timeout", "MECANUM_CONNECTION_TIMEOUT", "idle connection timeout, seconds", T_UINT, OFF(connection_timeout_s), 0, 1, 86400},
    {"--max-connections", "MECANUM_MAX_CONNECTIONS", "open connections at most", T_UINT, OFF(max_connections), 0, 1, 1000000},
    {"--per-ip-limit", "MECANUM_PER_IP_LIMIT", "connections per peer address, answered 503 past it (0: no limit)", T_UINT, OFF(per_ip_limit), 0, 0, 1000000},
    {"--header-timeout", "MECANUM_HEADER_TIMEOUT", "seconds a new connection has to send its request headers", T_DOUBLE, OFF(header_timeout_s), 0, 0.1, 3600},
    {"--min-rate", "MECANUM_MIN_RATE", "bytes/s an upload or download must keep up over --rate-window (0: no rule)", T_DOUBLE, OFF(min_rate), 0, 0, 1e12},
    {"--rate-window", "MECANUM_RATE_WINDOW", "seconds over which --min-rate is measured", T_DOUBLE, OFF(rate_window_s), 0, 0.1, 3600},
    {"--trusted-proxy", "MECANUM_TRUSTED_PROXY", "CIDR(s) of proxies whose X-Forwarded-For names the client", T_STRING, OFF(trusted_proxy), sizeof(((server_config *)0)->trusted_proxy), 0, 0},
    {"--cors-origin", "MECANUM_CORS_ORIGIN", "Access-Control-Allow-Origin value (empty: none)", T_STRING, OFF(cors_origin), sizeof(((server_config *)0)->cors_origin), 0, 0},
    {"--served-by", "MECANUM_SERVED_BY", "X-Served-By header (default: host name)", T_STRING, OFF(served_by), sizeof(((server_config *)0)->served_by), 0, 0},
    {"--grace", "MECANUM_GRACE", "seconds in-flight simulations get at shutdown", T_DOUBLE, OFF(grace_s), 0, 0, 3600},
    {"--sweep-sync-points", "MECANUM_SWEEP_SYNC_POINTS", "sweeps with more points run as jobs (202)", T_SIZE, OFF(sweep_sync_points), 0, 1, 1000000},
    {"--max-sweep-points", "MECANUM_MAX_SWEEP_POINTS", "most points in one sweep", T_SIZE, OFF(max_sweep_points), 0, 1, 1000000},
    {"--max-sweeps", "MECANUM_MAX_SWEEPS", "sweeps queued or running at once", T_UINT, OFF(max_sweeps), 0, 1, 10000},
    {"--max-jobs", "MECANUM_MAX_JOBS", "sweep jobs kept (finished ones too)", T_UINT, OFF(max_jobs), 0, 1, 100000},
    {"--job-ttl", "MECANUM_JOB_TTL", "seconds a finished job's result is kept", T_DOUBLE, OFF(job_ttl_s), 0, 1, 604800},
    {"--job-deadline", "MECANUM_JOB_DEADLINE", "wall-clock limit of a sweep job, seconds", T_DOUBLE, OFF(job_deadline_s), 0, 0.001, 604800},
    {"--client-queue", "MECANUM_CLIENT_QUEUE", "requests one client (address) may have waiting", T_UINT, OFF(client_queue), 0, 1, 1 << 20},
    {"--live-sessions", "MECANUM_LIVE_SESSIONS", "X-Live-Session sessions with a request in flight, all clients; a request that would open one more is answered 503", T_UINT, OFF(live_sessions), 0, 1, 1 << 20},
    {"--client-live-sessions", "MECANUM_CLIENT_LIVE_SESSIONS", "X-Live-Session sessions one client (address) may have with a request in flight", T_UINT, OFF(client_live_sessions), 0, 1, 1 << 20},
    {"--client-sweeps", "MECANUM_CLIENT_SWEEPS", "sweeps one client (address) may have queued or running", T_UINT, OFF(client_sweeps), 0, 1, 10000},
    {"--warm-cache", "MECANUM_WARM_CACHE", "bytes of big blocks each worker keeps mapped between requests (0: none; default: a quarter of the memory budget over the workers, at most 64 MiB)", T_SIZE, OFF(warm_cache), 0, 0, 1099511627776.0},
    {"--memory-budget", "MECANUM_MEMORY_BUDGET", "bytes all requests may hold at once (0: half of the cgroup or physical memory, 64 MiB..4 GiB)", T_SIZE, OFF(memory_budget), 0, 0, 1099511627776.0},
    {"--port-file", "MECANUM_PORT_FILE", "write the bound port to this file", T_STRING, OFF(port_file), sizeof(((server_config *)0)->port_file), 0, 0},
    {"--redis", "MECANUM_REDIS", "redis://[user:password@]host[:port][/db]: sweep jobs in Redis, shared by replicas (empty: in memory)", T_STRING, OFF(redis), sizeof(((server_config *)0)->redis), 0, 0},
    {"--redis-password-file", "MECANUM_REDIS_PASSWORD_FILE", "file holding Redis's password (one line; replaces the URL's; the URL may name the ACL user)", T_STRING, OFF(redis_password_file), sizeof(((server_config *)0)->redis_password_file), 0, 0},
    {"--redis-claim-after", "MECANUM_REDIS_CLAIM_AFTER", "seconds after which a silent replica's job points are taken over", T_DOUBLE, OFF(redis_claim_after_s), 0, 0.1, 3600},
    {"--api-gzip", "MECANUM_API_GZIP", "1: gzip JSON/CSV API replies for clients that accept it; 0: never (saves the workers' CPU where the network is fast)", T_UINT, OFF(api_gzip), 0, 0, 1},
    {"--preempt", "MECANUM_PREEMPT", "1: a client running on two or more busy workers (or the only one) lets another client's waiting work run in place of its paused model, at the next step chunk; 0: work runs to its end", T_UINT, OFF(preempt), 0, 0, 1},
    {"--cancel-on-hangup", "MECANUM_CANCEL_ON_HANGUP", "1: stop the work of a request whose client closes the connection while it waits (a client that half-closes after its request counts as gone); 0: never", T_UINT, OFF(cancel_on_hangup), 0, 0, 1},
    {"--quiet", "MECANUM_QUIET", "no access log", T_FLAG, OFF(quiet), 0, 0, 1},
};
#define NOPTS (sizeof opts / sizeof opts[0])

static void defaults(server_config *c)
{
    memset(c, 0, sizeof *c);
    c->port = 8080;
    snprintf(c->bind, sizeof c->bind, "0.0.0.0");
    long n = sysconf(_SC_NPROCESSORS_ONLN);
    c->workers = n > 0 ? (unsigned)n : 1;
    c->queue = 0; /* set from workers after parsing */
    snprintf(c->static_dir, sizeof c->static_dir, "static");
    snprintf(c->presets_dir, sizeof c->presets_dir, "%s", MECANUM_PRESETS_DIR);
    c->max_body = 1 << 20;
    api_limits_default(&c->limits);
    c->limits.deadline_s = 30.0;
    c->connection_timeout_s = 30;
    c->max_connections = 1000;
    /* a lab behind one NAT address: 30 browsers x ~6 connections each */
    c->per_ip_limit = 256;
    c->header_timeout_s = 10;
    /* 50 KiB/s (400 kbit/s): slower than any working Wi-Fi, faster than a
     * reader that takes 256 kB every 10 s to hold a 40 MB reply */
    c->min_rate = 51200;
    c->rate_window_s = 10;
    c->grace_s = 10.0;
    c->sweep_sync_points = 256;
    c->max_sweep_points = 10000;
    c->max_sweeps = 64; /* a class's maps; one client has at most client_sweeps */
    c->max_jobs = 64;
    c->job_ttl_s = 600;
    c->job_deadline_s = 1800;
    c->client_sweeps = 4;
    c->redis_claim_after_s = 15;
    c->api_gzip = 1; /* a class on one Wi-Fi: bytes cost more than CPU */
    c->cancel_on_hangup = 1; /* a cancelled map frees the workers at once */
    c->preempt = 1;          /* one client cannot hold every worker (sched/pool.h) */
    c->client_queue = 128; /* a class behind one NAT address, each pressing Run */
    c->live_sessions = 1024;       /* a few classes dragging at once; ~200 bytes each */
    c->client_live_sessions = 64; /* a class behind one NAT address, a tab or two each */
    c->warm_cache = WARM_CACHE_AUTO;
    if (gethostname(c->served_by, sizeof c->served_by - 1) != 0)
        snprintf(c->served_by, sizeof c->served_by, "mecanum-server");
}

static int set_value(server_config *c, const opt *o, const char *v, FILE *err)
{
    char *base = (char *)c + o->offset;
    if (o->type == T_STRING) {
        if (strlen(v) >= o->size) {
            fprintf(err, "mecanum-server: %s is too long\n", o->flag);
            return -EINVAL;
        }
        memcpy(base, v, strlen(v) + 1);
        return 0;
    }
    if (o->type == T_FLAG) {
        *(int *)(void *)base = !(strcmp(v, "0") == 0 || strcmp(v, "false") == 0 || strcmp(v, "") == 0);
        return 0;
    }
    char *end = NULL;
    errno = 0;
    double d = strtod(v, &end);
    if (errno || end == v || *end != '\0' || !isfinite(d) || d < o->lo || d > o->hi ||
        (o->type != T_DOUBLE && d != floor(d))) {
        fprintf(err, "mecanum-server: %s must be a %s between %g and %g, not '%s'\n", o->flag,
                o->type == T_DOUBLE ? "number" : "whole number", o->lo, o->hi, v);
        return -EINVAL;
    }
    switch (o->type) {
    case T_INT: *(int *)(void *)base = (int)d; break;
    case T_UINT: *(unsigned *)(void *)base = (unsigned)d; break;
    case T_SIZE: *(size_t *)(void *)base = (size_t)d; break;
    default: *(double *)(void *)base = d; break;
    }
    return 0;
}

static void usage(FILE *out, const server_config *d)
{
    fprintf(out, "usage: mecanum-server [options]\n"
                 "       mecanum-server --probe   (exit 0 if the server on MECANUM_PORT is healthy)\n"
                 "Serves the simulation API and the explorer page. Every option can also be\n"
                 "set by the environment variable shown; a flag wins.\n\n");
    for (size_t i = 0; i < NOPTS; i++) {
        const opt *o = &opts[i];
        const char *base = (const char *)d + o->offset;
        char def[64];
        switch (o->type) {
        case T_INT: snprintf(def, sizeof def, "%d", *(const int *)(const void *)base); break;
        case T_UINT: snprintf(def, sizeof def, "%u", *(const unsigned *)(const void *)base); break;
        case T_SIZE: snprintf(def, sizeof def, "%zu", *(const size_t *)(const void *)base); break;
        case T_DOUBLE: snprintf(def, sizeof def, "%g", *(const double *)(const void *)base); break;
        case T_FLAG: snprintf(def, sizeof def, "off"); break;
        default: snprintf(def, sizeof def, "%.40s", base); break;
        }
        if (o->offset == OFF(queue))
            snprintf(def, sizeof def, "%u", 1024 > 64 * d->workers ? 1024 : 64 * d->workers);
        fprintf(out, "  %-22s %-28s %s [%s]\n", o->flag, o->env, o->help, def);
    }
}

int config_load(server_config *c, int argc, char **argv, FILE *out, FILE *err)
{
    defaults(c);
    for (size_t i = 0; i < NOPTS; i++) {
        const char *v = getenv(opts[i].env);
        if (v && set_value(c, &opts[i], v, err) != 0)
            return -EINVAL;
    }
    for (int a = 1; a < argc; a++) {
        if (strcmp(argv[a], "--help") == 0 || strcmp(argv[a], "-h") == 0) {
            server_config d;
            defaults(&d);
            usage(out, &d);
            return 1;
        }
        const opt *o = NULL;
        const char *val = NULL;
        for (size_t i = 0; i < NOPTS && !o; i++) {
            size_t n = strlen(opts[i].flag);
            if (strncmp(argv[a], opts[i].flag, n) == 0 && (argv[a][n] == '\0' || argv[a][n] == '=')) {
                o = &opts[i];
                if (argv[a][n] == '=')
                    val = argv[a] + n + 1;
            }
        }
        if (!o) {
            fprintf(err, "mecanum-server: unknown option '%s' (see --help)\n", argv[a]);
            return -EINVAL;
        }
        if (!val && o->type == T_FLAG)
            val = "1";
        if (!val) {
            if (a + 1 >= argc) {
                fprintf(err, "mecanum-server: %s needs a value\n", o->flag);
                return -EINVAL;
            }
            val = argv[++a];
        }
        if (set_value(c, o, val, err) != 0)
            return -EINVAL;
    }
    if (trusted_proxies_parse(c->trusted_proxy, &c->proxies) != 0) {
        fprintf(err, "mecanum-server: --trusted-proxy '%s' is not a list of at most %d CIDRs "
                     "(e.g. 172.16.0.0/12,fd00::/8)\n", c->trusted_proxy, TRUSTED_PROXY_MAX);
        return -EINVAL;
    }
    char why[160];
    if (c->redis[0] && redis_url_parse(c->redis, &c->redis_url, why, sizeof why) != 0) {
        /* the URL itself is not echoed: it may hold a password */
        fprintf(err, "mecanum-server: --redis / MECANUM_REDIS is not a Redis URL: %s "
                     "(expected redis://[user:password@]host[:port][/db])\n", why);
        return -EINVAL;
    }
    if (c->redis[0] && c->redis_password_file[0] &&
        redis_url_password_file(c->redis_password_file, &c->redis_url, why, sizeof why) != 0) {
        fprintf(err, "mecanum-server: --redis-password-file %s: %s\n", c->redis_password_file, why);
        return -EINVAL;
    }
    if (c->redis[0] && c->redis_url.user[0] && !c->redis_url.password[0]) {
        fprintf(err, "mecanum-server: --redis names the user '%s' but no password: write it after ':' "
                     "or give --redis-password-file\n", c->redis_url.user);
        return -EINVAL;
    }
    if (c->queue == 0) /* admission is by cost (the budget): the count only bounds bookkeeping */
        c->queue = 1024 > 64 * c->workers ? 1024 : 64 * c->workers;
    if (c->memory_budget == 0)
        c->memory_budget = budget_default_bytes();
    if (c->warm_cache == WARM_CACHE_AUTO) { /* idle caches stay well inside the budget */
        const size_t share = c->memory_budget / 4 / c->workers;
        c->warm_cache = share < WARM_CACHE_DEFAULT_MAX ? share : WARM_CACHE_DEFAULT_MAX;
    }
    /* one comparison queues one job per model: it must fit */
    if (c->queue < API_MAX_MODELS)
        c->queue = API_MAX_MODELS;
    return 0;
}
