/* redis_requests.c - what the request connection does for the HTTP side:
 * admission, status, result and cancel of a Redis job, and the end of a
 * job (which the dispatcher also uses, on its own connection).  See
 * redis_jobs.h. */
#include "redis_jobs_internal.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "base/clock.h"
#include "jobs/job_id.h"

static void job_key(char *out, size_t n, const char *what, const char *id)
{
    snprintf(out, n, RK_PREFIX "%s:%s", what, id);
}

int redis_job_end(redis_conn *c, const redis_jobs_config *cfg, const char *id, const char *status,
                  const api_error *err)
{
    char hash[RK_KEY_MAX], cells[RK_KEY_MAX], seen[RK_KEY_MAX], stream[RK_KEY_MAX], ttl[32], fin[32], est[16];
    redis_job_key(hash, "job", id);
    redis_job_key(cells, "cells", id);
    redis_job_key(seen, "seen", id);
    redis_job_key(stream, "points", id);
    snprintf(ttl, sizeof ttl, "%.0f", ceil(cfg->ttl_s));
    snprintf(fin, sizeof fin, "%.3f", redis_wall_s());
    const char *argv[20] = {"EVAL", END_LUA, "4", hash, cells, seen, stream, id, status, ttl, fin};
    int argc = 11;
    if (err) {
        snprintf(est, sizeof est, "%d", err->status);
        const char *f[] = {"err_status", est, "err_code", err->code, "err_field", err->field,
                           "err_msg", err->message};
        for (int i = 0; i < 8; i++)
            argv[argc++] = f[i];
    }
    redisReply *r = redis_conn_argv(c, argc, argv, NULL);
    if (!r)
        return -ENOTCONN;
    int ended = redis_reply_is(r, REDIS_REPLY_INTEGER) && r->integer == 1;
    if (redis_reply_is(r, REDIS_REPLY_ERROR)) { /* LOADING, BUSY, OOM...: not ended, say so */
        fprintf(stderr, "mecanum-server: redis: ending job %s: %s\n", id, r->str);
        ended = -EAGAIN;
    }
    freeReplyObject(r);
    return ended;
}

/* ---- spec ---- */

/* The sweep as a request sweep_decode takes back: axes as explicit values
 * (cJSON prints each double so that it reads back the same). */
static char *encode_spec(const sweep *s)
{
    cJSON *root = cJSON_CreateObject(), *params = cJSON_CreateArray();
    char *text = NULL;
    if (!root || !params || !cJSON_AddItemReferenceToObject(root, "base", s->base) ||
        !cJSON_AddItemToObject(root, "parameters", params)) {
        cJSON_Delete(params);
        goto out;
    }
    for (int i = 0; i < s->nparams; i++) {
        cJSON *p = cJSON_CreateObject();
        cJSON *vals = cJSON_CreateDoubleArray(s->axis[i], (int)s->n[i]);
        if (!cJSON_AddItemToArray(params, p) || !vals || !cJSON_AddStringToObject(p, "path", s->paths[i]) ||
            !cJSON_AddItemToObject(p, "values", vals)) {
            cJSON_Delete(vals);
            goto out;
        }
    }
    if (cJSON_AddStringToObject(root, "metric", sweep_metric_name(s->metric)))
        text = cJSON_PrintUnformatted(root);
out:
    cJSON_Delete(root); /* the base is only referenced */
    return text;
}

/* ---- submit ---- */

/* Under req_lock: ADMIT_LUA, checking the client's cap only (dry) or
 * publishing the staged job, whose deadline (wall clock, shared by the
 * replicas) is `waited` seconds earlier than a job arriving now would
 * get.  0, -EDQUOT, -EAGAIN, -ENOTCONN (no answer: the script may have
 * run), -EIO. */
static int admit(redis_jobs *r, const sweep *s, const char *spec, const char *client, double waited,
                 const char *id, const char *token, int dry)
{
    char hash[RK_KEY_MAX], stream[RK_KEY_MAX], staging[RK_KEY_MAX], cset[FQ_KEY_MAX + 32], kept[16], per[16],
        now_s[32], exp_s[32], pts[24], models[16], dl[32];
    const double now = redis_wall_s();
    redis_job_key(hash, "job", id);
    redis_job_key(stream, "points", id);
    redis_job_key(staging, "staging", id);
    job_key(cset, sizeof cset, "client", client);
    snprintf(kept, sizeof kept, "%zu", r->cfg.max_kept);
    snprintf(per, sizeof per, "%zu", r->cfg.max_per_client);
    snprintf(now_s, sizeof now_s, "%.3f", now);
    snprintf(exp_s, sizeof exp_s, "%.0f", ceil(r->cfg.deadline_s + r->cfg.ttl_s));
    snprintf(pts, sizeof pts, "%zu", s->points);
    snprintf(models, sizeof models, "%d", s->model_count - 1);
    snprintf(dl, sizeof dl, "%.3f", now - waited + r->cfg.deadline_s);
    const char *argv[] = {"EVAL", ADMIT_LUA, "5", RK_JOBS, cset, hash, stream, staging, id, kept, per, now_s,
                          exp_s, client, pts, dry ? "1" : "0",
                          "spec", spec, "client", client, "token", token, "status", "queued", "points", pts, "done", "0",
                          "models", models, "created", now_s, "deadline", dl};
    redisReply *rep = redis_conn_argv(&r->req, (int)(sizeof argv / sizeof argv[0]), argv, NULL);
    if (!rep)
        return -ENOTCONN;
    int rc = -EIO;
    if (redis_reply_is(rep, REDIS_REPLY_INTEGER))
        rc = rep->integer == 0 ? 0 : rep->integer == -1 ? -EDQUOT : rep->integer == -2 ? -EAGAIN : -EIO;
    else if (redis_reply_is(rep, REDIS_REPLY_ERROR))
        fprintf(stderr, "mecanum-server: redis: admitting a job: %s\n", rep->str);
    freeReplyObject(rep);
    return rc;
}

/* Under req_lock: one entry per point in staging:<id>, pipelined in
 * chunks, which no dispatcher reads (ADMIT_LUA publishes it).  Its expiry
 * is the second command sent, so a submission that fails holds nothing
 * for long; -ENOTCONN or -EIO leave the staging to that expiry. */
static int stage_points(redis_jobs *r, const char *id, size_t points)
{
    enum { CHUNK = 512 };
    char staging[RK_KEY_MAX];
    redis_job_key(staging, "staging", id);
    for (size_t first = 0; first < points; first += CHUNK) {
        const size_t n = points - first < CHUNK ? points - first : CHUNK;
        size_t sent = 0;
        for (size_t i = 0; i < n; i++) {
            char k[24];
            snprintf(k, sizeof k, "%zu", first + i);
            const char *argv[] = {"XADD", staging, "*", "j", id, "k", k};
            const char *expire[] = {"EXPIRE", staging, REDIS_STAGING_TTL};
            if (redis_conn_append_argv(&r->req, 7, argv, NULL) != 0)
                return -ENOTCONN; /* the connection is dropped: no reply is left for later */
            sent++;
            if (first + i == 0) {
                if (redis_conn_append_argv(&r->req, 3, expire, NULL) != 0)
                    return -ENOTCONN;
                sent++;
            }
        }
        int bad = 0;
        for (size_t i = 0; i < sent; i++) {
            redisReply *rep = redis_conn_get_reply(&r->req);
            if (!rep)
                return -ENOTCONN;
            bad |= redis_reply_is(rep, REDIS_REPLY_ERROR);
            freeReplyObject(rep);
        }
        if (bad)
            return -EIO;
    }
    return 0;
}

/* Under req_lock: the jobs whose publication got no answer, deleted while
 * Redis answers (see DROP_LUA). */
static void drop_orphans(redis_jobs *r)
{
    while (r->norphans > 0) {
        const char *id = r->orphans[r->norphans - 1];
        char keys[5][RK_KEY_MAX];
        static const char *const what[] = {"job", "cells", "seen", "points", "staging"};
        for (int i = 0; i < 5; i++)
            redis_job_key(keys[i], what[i], id);
        const char *argv[] = {"EVAL", DROP_LUA, "6", keys[0], keys[1], keys[2], keys[3], keys[4], RK_JOBS, id};
        redisReply *rep = redis_conn_argv(&r->req, 10, argv, NULL);
        if (!redis_reply_is(rep, REDIS_REPLY_INTEGER)) {
            if (rep)
                freeReplyObject(rep);
            return; /* tried again at the next submission */
        }
        freeReplyObject(rep);
        r->norphans--;
    }
}

/* Under req_lock: remembers a job whose publication may have run. */
static void add_orphan(redis_jobs *r, const char *id)
{
    if (r->norphans == REDIS_ORPHANS_MAX) /* the oldest is left to its keys' expiry */
        memmove(r->orphans[0], r->orphans[1], (REDIS_ORPHANS_MAX - 1) * sizeof r->orphans[0]);
    else
        r->norphans++;
    snprintf(r->orphans[r->norphans - 1], sizeof r->orphans[0], "%s", id);
}

int redis_jobs_submit(redis_jobs *r, const sweep *s, const char *client, double arrived, char *id, char *token)
{
    if (job_id_new(id) != 0 || job_id_new(token) != 0)
        return -EIO;
    char *spec = encode_spec(s);
    if (!spec)
        return -ENOMEM;
    ms_mutex_lock(&r->req_lock);
    const double waited = arrived > 0 ? clock_mono_s() - arrived : 0; /* in the queue, decoding */
    drop_orphans(r);
    int rc = admit(r, s, spec, client, waited, id, token, 1); /* a client at its cap stages nothing */
    if (rc == 0)
        rc = stage_points(r, id, s->points);
    if (rc == 0) {
        rc = admit(r, s, spec, client, waited, id, token, 0);
        if (rc == -ENOTCONN) /* it may have run: the client never sees this id */
            add_orphan(r, id);
    }
    ms_mutex_unlock(&r->req_lock);
    free(spec);
    if (rc == 0) { /* and this one, should its dispatcher be busy rather than waiting in Redis */
        ms_mutex_lock(&r->lock);
        r->kick = 1;
        pthread_cond_signal(&r->wake);
        ms_mutex_unlock(&r->lock);
    }
    return rc;
}

/* ---- status ---- */

static const char *const INFO_FIELDS[] = {"status", "points", "done", "created", "finished",
                                          "err_status", "err_code", "err_field", "err_msg"};
#define NINFO (sizeof INFO_FIELDS / sizeof INFO_FIELDS[0])

static void copy_str(char *dst, size_t cap, const redisReply *v)
{
    dst[0] = '\0';
    if (redis_reply_is(v, REDIS_REPLY_STRING))
        snprintf(dst, cap, "%.*s", (int)v->len, v->str);
}

static double reply_double(const redisReply *v)
{
    return redis_reply_is(v, REDIS_REPLY_STRING) ? strtod(v->str, NULL) : 0;
}

static int parse_status(const char *s, sweep_job_status *out)
{
    static const struct { const char *name; sweep_job_status st; } map[] = {
        {"queued", SWEEP_QUEUED}, {"done", SWEEP_DONE}, {"failed", SWEEP_FAILED}, {"cancelled", SWEEP_CANCELLED}};
    for (size_t i = 0; i < sizeof map / sizeof map[0]; i++)
        if (strcmp(s, map[i].name) == 0) {
            *out = map[i].st;
            return 0;
        }
    return -1;
}

/* Fills *info from an HMGET of INFO_FIELDS and the hash's PTTL (ms). */
static int fill_info(const char *id, const redisReply *h, long long pttl_ms, sweep_job_info *info)
{
    memset(info, 0, sizeof *info);
    snprintf(info->id, sizeof info->id, "%s", id);
    char st[16];
    copy_str(st, sizeof st, h->element[0]);
    if (!st[0])
        return -ENOENT;
    if (parse_status(st, &info->status) != 0)
        return -EIO;
    info->points = (size_t)redis_reply_ll(h->element[1], 0);
    info->points_done = (size_t)redis_reply_ll(h->element[2], 0);
    if (info->status == SWEEP_QUEUED && info->points_done > 0)
        info->status = SWEEP_RUNNING;
    info->progress = info->points ? (double)info->points_done / (double)info->points : 1.0;
    const int ended = info->status != SWEEP_QUEUED && info->status != SWEEP_RUNNING;
    const double created = reply_double(h->element[3]);
    info->elapsed_s = fmax(0, (ended ? reply_double(h->element[4]) : redis_wall_s()) - created);
    info->expires_in_s = ended ? (pttl_ms > 0 ? (double)pttl_ms / 1000 : 0) : -1;
    if (info->status == SWEEP_FAILED) {
        info->error.status = (int)redis_reply_ll(h->element[5], 500);
        copy_str(info->error.code, sizeof info->error.code, h->element[6]);
        copy_str(info->error.field, sizeof info->error.field, h->element[7]);
        copy_str(info->error.message, sizeof info->error.message, h->element[8]);
    }
    return 0;
}

/* On c, under its lock. */
static int read_info(redis_conn *c, const char *id, sweep_job_info *info)
{
    char hash[RK_KEY_MAX];
    redis_job_key(hash, "job", id);
    const char *argv[2 + NINFO] = {"HMGET", hash};
    for (size_t i = 0; i < NINFO; i++)
        argv[2 + i] = INFO_FIELDS[i];
    const char *pttl[] = {"PTTL", hash};
    if (redis_conn_append_argv(c, 2 + NINFO, argv, NULL) != 0 || redis_conn_append_argv(c, 2, pttl, NULL) != 0)
        return -ENOTCONN;
    redisReply *h = redis_conn_get_reply(c);
    redisReply *t = h ? redis_conn_get_reply(c) : NULL;
    int rc = -ENOTCONN;
    if (h && t)
        rc = redis_reply_is(h, REDIS_REPLY_ARRAY) && h->elements == NINFO
                 ? fill_info(id, h, redis_reply_ll(t, -1), info)
                 : -EIO;
    if (h)
        freeReplyObject(h);
    if (t)
        freeReplyObject(t);
    return rc;
}

int redis_jobs_info(redis_jobs *r, const char *id, sweep_job_info *info)
{
    ms_mutex_lock(&r->http_lock);
    int rc = read_info(&r->http, id, info);
    ms_mutex_unlock(&r->http_lock);
    return rc;
}

/* ---- result ---- */

/* Every cell as a finished point writes it: a metric or an error bar is a
 * distance, an angle's size or a speed's difference, finite and >= 0.
 * Redis is outside the server: a cell changed there (or a record cut
 * short) fails the job, saying which, rather than reaching a client as
 * if computed.  0, or -EBADMSG with *e. */
static int check_cells(const sweep *sw, size_t slots, api_error *e)
{
    for (size_t m = 0; m < slots; m++)
        for (size_t k = 0; k < sw->points; k++) {
            const double v = sw->grid[m * sw->points + k];
            if (!isfinite(v) || v < 0) {
                api_error_set(e, 500, "corrupt_result", NULL,
                              "the stored %s of point %zu is %g, which no computation gives: the job's "
                              "cells in Redis were changed",
                              m < slots / 2 ? "metric" : "error bar", k, v);
                return -EBADMSG;
            }
        }
    return 0;
}

/* The grid from the packed cells (sweep_slots doubles per point: the
 * values, then the error bars), checked, encoded as the in-memory job's
 * result.  -EBADMSG with *e: cells that no computation writes. */
static int encode_result(redis_jobs *r, const redisReply *spec, const redisReply *cells, char **body,
                         size_t *len, api_error *e)
{
    sweep sw;
    if (!redis_reply_is(spec, REDIS_REPLY_STRING) ||
        sweep_decode_trusted(spec->str, spec->len, &r->cfg.limits, r->cfg.max_points, &sw, e) != 0)
        return -EIO;
    const size_t models = sweep_slots(&sw);
    int rc = -EBADMSG;
    if (!redis_reply_is(cells, REDIS_REPLY_STRING) || cells->len != 8 * models * sw.points) {
        api_error_set(e, 500, "corrupt_result", NULL, "the job's cells in Redis are %zu bytes, not the %zu its %zu points make",
                      redis_reply_is(cells, REDIS_REPLY_STRING) ? cells->len : 0, 8 * models * sw.points, sw.points);
    } else {
        for (size_t k = 0; k < sw.points; k++)
            for (size_t m = 0; m < models; m++)
                memcpy(&sw.grid[m * sw.points + k], cells->str + 8 * (k * models + m), 8);
        rc = check_cells(&sw, models, e);
    }
    if (rc == 0) {
        outbuf b;
        outbuf_init(&b, 0);
        rc = sweep_write_json(&b, &sw) == 0 ? 0 : -ENOMEM;
        if (rc == 0)
            *body = outbuf_steal(&b, len);
        else
            outbuf_free(&b);
    }
    sweep_free(&sw);
    return rc;
}

/* Under req_lock: a done job whose cells failed the check ends failed
 * with e, and *info says so. */
static void spoil(redis_jobs *r, const char *id, const api_error *e, sweep_job_info *info)
{
    char hash[RK_KEY_MAX], est[16];
    redis_job_key(hash, "job", id);
    snprintf(est, sizeof est, "%d", e->status);
    const char *argv[] = {"EVAL", SPOIL_LUA, "1", hash, est, e->code, e->field, e->message};
    redisReply *rep = redis_conn_argv(&r->req, 8, argv, NULL);
    if (rep)
        freeReplyObject(rep);
    fprintf(stderr, "mecanum-server: redis: job %s failed on reading its result: %s\n", id, e->message);
    if (read_info(&r->req, id, info) != 0 || info->status != SWEEP_FAILED) { /* say so, even if not stored */
        info->status = SWEEP_FAILED;
        info->error = *e;
    }
}

int redis_jobs_result(redis_jobs *r, const char *id, sweep_job_info *info, char **body, size_t *len)
{
    *body = NULL;
    *len = 0;
    char hash[RK_KEY_MAX], cells[RK_KEY_MAX];
    redis_job_key(hash, "job", id);
    redis_job_key(cells, "cells", id);
    ms_mutex_lock(&r->req_lock);
    int rc = read_info(&r->req, id, info);
    redisReply *spec = NULL, *grid = NULL;
    if (rc == 0 && info->status != SWEEP_DONE)
        rc = -EBUSY;
    if (rc == 0) {
        spec = redis_conn_cmd(&r->req, "HGET %s spec", hash);
        grid = spec ? redis_conn_cmd(&r->req, "GET %s", cells) : NULL;
        rc = spec && grid ? 0 : -ENOTCONN;
    }
    ms_mutex_unlock(&r->req_lock);
    api_error e;
    if (rc == 0)
        rc = encode_result(r, spec, grid, body, len, &e); /* decoding: no lock needed */
    if (spec)
        freeReplyObject(spec);
    if (grid)
        freeReplyObject(grid);
    if (rc == -EBADMSG) {
        ms_mutex_lock(&r->req_lock);
        spoil(r, id, &e, info);
        ms_mutex_unlock(&r->req_lock);
        rc = -EBUSY;
    }
    return rc;
}

/* ---- cancel ---- */

/* On the http connection, under its lock: 0 if `client` submitted job id
 * or `token` is its, -EPERM if not, -ENOTCONN. */
static int may_delete(redis_jobs *r, const char *hash, const char *client, const char *token)
{
    redisReply *h = redis_conn_cmd(&r->http, "HMGET %s client token", hash);
    if (!h)
        return -ENOTCONN;
    int rc = -EPERM;
    if (redis_reply_is(h, REDIS_REPLY_ARRAY) && h->elements == 2) {
        char who[FQ_KEY_MAX + 1], want[SWEEP_JOB_ID_LEN + 1];
        copy_str(who, sizeof who, h->element[0]);
        copy_str(want, sizeof want, h->element[1]);
        if (strcmp(who, client) == 0 || job_token_equal(want, token))
            rc = 0;
    }
    freeReplyObject(h);
    return rc;
}

int redis_jobs_cancel(redis_jobs *r, const char *id, const char *client, const char *token, sweep_job_info *info)
{
    char hash[RK_KEY_MAX], cells[RK_KEY_MAX], seen[RK_KEY_MAX], stream[RK_KEY_MAX];
    redis_job_key(hash, "job", id);
    redis_job_key(cells, "cells", id);
    redis_job_key(seen, "seen", id);
    redis_job_key(stream, "points", id);
    ms_mutex_lock(&r->http_lock);
    int rc = read_info(&r->http, id, info);
    if (rc == 0)
        rc = may_delete(r, hash, client, token);
    if (rc == 0) {
        const char *argv[] = {"EVAL", FORGET_LUA, "5", hash, cells, seen, stream, RK_JOBS, id};
        redisReply *rep = redis_conn_argv(&r->http, 9, argv, NULL);
        const long long v = redis_reply_is(rep, REDIS_REPLY_INTEGER) ? rep->integer : -2;
        rc = !rep ? -ENOTCONN : v == 1 ? 1 : v == -1 ? -ENOENT : v == 0 ? 0 : -EIO;
        if (rep)
            freeReplyObject(rep);
        if (rc == 0) {
            int ended = redis_job_end(&r->http, &r->cfg, id, "cancelled", NULL);
            rc = ended < 0 ? -ENOTCONN : 0; /* the client retries, as when Redis is down */
            if (rc == 0)
                read_info(&r->http, id, info);
        }
    }
    ms_mutex_unlock(&r->http_lock);
    return rc;
}
