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

/* Under req_lock: the record, atomically against the caps; its deadline
 * (wall clock, shared by the replicas) is `waited` seconds earlier than a
 * job arriving now would get. */
static int admit(redis_jobs *r, const sweep *s, const char *spec, const char *client, double waited,
                 const char *id)
{
    char hash[RK_KEY_MAX], stream[RK_KEY_MAX], cset[FQ_KEY_MAX + 32], kept[16], per[16], now_s[32], exp_s[32],
        pts[24], models[16], dl[32];
    const double now = redis_wall_s();
    redis_job_key(hash, "job", id);
    redis_job_key(stream, "points", id);
    job_key(cset, sizeof cset, "client", client);
    snprintf(kept, sizeof kept, "%zu", r->cfg.max_kept);
    snprintf(per, sizeof per, "%zu", r->cfg.max_per_client);
    snprintf(now_s, sizeof now_s, "%.3f", now);
    snprintf(exp_s, sizeof exp_s, "%.0f", ceil(r->cfg.deadline_s + r->cfg.ttl_s));
    snprintf(pts, sizeof pts, "%zu", s->points);
    snprintf(models, sizeof models, "%d", s->model_count - 1);
    snprintf(dl, sizeof dl, "%.3f", now - waited + r->cfg.deadline_s);
    const char *argv[] = {"EVAL", ADMIT_LUA, "4", RK_JOBS, cset, hash, stream, id, kept, per, now_s, exp_s,
                          "spec", spec, "client", client, "status", "queued", "points", pts, "done", "0",
                          "models", models, "created", now_s, "deadline", dl};
    redisReply *rep = redis_conn_argv(&r->req, (int)(sizeof argv / sizeof argv[0]), argv, NULL);
    if (!rep)
        return -ENOTCONN;
    int rc = -EIO;
    if (redis_reply_is(rep, REDIS_REPLY_INTEGER))
        rc = rep->integer == 0 ? 0 : rep->integer == -1 ? -EDQUOT : -EAGAIN;
    else if (redis_reply_is(rep, REDIS_REPLY_ERROR))
        fprintf(stderr, "mecanum-server: redis: admitting a job: %s\n", rep->str);
    freeReplyObject(rep);
    return rc;
}

/* Under req_lock: one entry per point in the job's stream, pipelined in
 * chunks.  NOMKSTREAM: a job ended meanwhile has no stream, and must not
 * get one back without a group or an expiry. */
static int enqueue_points(redis_jobs *r, const char *id, size_t points)
{
    enum { CHUNK = 512 };
    char stream[RK_KEY_MAX];
    redis_job_key(stream, "points", id);
    for (size_t first = 0; first < points; first += CHUNK) {
        const size_t n = points - first < CHUNK ? points - first : CHUNK;
        for (size_t i = 0; i < n; i++) {
            char k[24];
            snprintf(k, sizeof k, "%zu", first + i);
            const char *argv[] = {"XADD", stream, "NOMKSTREAM", "*", "j", id, "k", k};
            if (redis_conn_append_argv(&r->req, 8, argv, NULL) != 0)
                return -ENOTCONN;
        }
        int bad = 0;
        for (size_t i = 0; i < n; i++) {
            redisReply *rep = redis_conn_get_reply(&r->req);
            if (!rep)
                return -ENOTCONN;
            bad |= !redis_reply_is(rep, REDIS_REPLY_STRING);
            freeReplyObject(rep);
        }
        if (bad)
            return -EIO;
    }
    return 0;
}

int redis_jobs_submit(redis_jobs *r, const sweep *s, const char *client, double arrived, char *id)
{
    if (job_id_new(id) != 0)
        return -EIO;
    char *spec = encode_spec(s);
    if (!spec)
        return -ENOMEM;
    ms_mutex_lock(&r->req_lock);
    const double waited = arrived > 0 ? clock_mono_s() - arrived : 0; /* in the queue, decoding */
    int rc = admit(r, s, spec, client, waited, id);
    if (rc == 0) {
        rc = enqueue_points(r, id, s->points);
        if (rc != 0) { /* not all points are in: the job cannot finish */
            api_error e;
            api_error_set(&e, 503, "queue_unavailable", NULL, "Redis failed while the job's points were queued");
            redis_job_end(&r->req, &r->cfg, id, "failed", &e);
        }
    }
    if (rc == 0) { /* wakes the idle replicas; a lost wake costs them POLL_S */
        redisReply *w = redis_conn_cmd(&r->req, "XADD " RK_SUBMITTED " MAXLEN ~ 64 * j %s", id);
        if (w)
            freeReplyObject(w);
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

/* Under req_lock. */
static int read_info(redis_jobs *r, const char *id, sweep_job_info *info)
{
    char hash[RK_KEY_MAX];
    redis_job_key(hash, "job", id);
    const char *argv[2 + NINFO] = {"HMGET", hash};
    for (size_t i = 0; i < NINFO; i++)
        argv[2 + i] = INFO_FIELDS[i];
    const char *pttl[] = {"PTTL", hash};
    if (redis_conn_append_argv(&r->req, 2 + NINFO, argv, NULL) != 0 ||
        redis_conn_append_argv(&r->req, 2, pttl, NULL) != 0)
        return -ENOTCONN;
    redisReply *h = redis_conn_get_reply(&r->req);
    redisReply *t = h ? redis_conn_get_reply(&r->req) : NULL;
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
    ms_mutex_lock(&r->req_lock);
    int rc = read_info(r, id, info);
    ms_mutex_unlock(&r->req_lock);
    return rc;
}

/* ---- result ---- */

/* The grid from the packed cells (sweep_slots doubles per point: the
 * values, then the error bars), encoded as the in-memory job's result. */
static int encode_result(redis_jobs *r, const redisReply *spec, const redisReply *cells, char **body,
                         size_t *len)
{
    sweep sw;
    api_error e;
    if (!redis_reply_is(spec, REDIS_REPLY_STRING) ||
        sweep_decode_trusted(spec->str, spec->len, &r->cfg.limits, r->cfg.max_points, &sw, &e) != 0)
        return -EIO;
    const size_t models = sweep_slots(&sw);
    int rc = -EIO;
    if (redis_reply_is(cells, REDIS_REPLY_STRING) && cells->len == 8 * models * sw.points) {
        for (size_t k = 0; k < sw.points; k++)
            for (size_t m = 0; m < models; m++)
                memcpy(&sw.grid[m * sw.points + k], cells->str + 8 * (k * models + m), 8);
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

int redis_jobs_result(redis_jobs *r, const char *id, sweep_job_info *info, char **body, size_t *len)
{
    *body = NULL;
    *len = 0;
    char hash[RK_KEY_MAX], cells[RK_KEY_MAX];
    redis_job_key(hash, "job", id);
    redis_job_key(cells, "cells", id);
    ms_mutex_lock(&r->req_lock);
    int rc = read_info(r, id, info);
    redisReply *spec = NULL, *grid = NULL;
    if (rc == 0 && info->status != SWEEP_DONE)
        rc = -EBUSY;
    if (rc == 0) {
        spec = redis_conn_cmd(&r->req, "HGET %s spec", hash);
        grid = spec ? redis_conn_cmd(&r->req, "GET %s", cells) : NULL;
        rc = spec && grid ? 0 : -ENOTCONN;
    }
    ms_mutex_unlock(&r->req_lock);
    if (rc == 0)
        rc = encode_result(r, spec, grid, body, len); /* decoding: no lock needed */
    if (spec)
        freeReplyObject(spec);
    if (grid)
        freeReplyObject(grid);
    return rc;
}

/* ---- cancel ---- */

int redis_jobs_cancel(redis_jobs *r, const char *id, sweep_job_info *info)
{
    char hash[RK_KEY_MAX], cells[RK_KEY_MAX], seen[RK_KEY_MAX], stream[RK_KEY_MAX];
    redis_job_key(hash, "job", id);
    redis_job_key(cells, "cells", id);
    redis_job_key(seen, "seen", id);
    redis_job_key(stream, "points", id);
    ms_mutex_lock(&r->req_lock);
    int rc = read_info(r, id, info);
    if (rc == 0) {
        const char *argv[] = {"EVAL", FORGET_LUA, "5", hash, cells, seen, stream, RK_JOBS, id};
        redisReply *rep = redis_conn_argv(&r->req, 9, argv, NULL);
        const long long v = redis_reply_is(rep, REDIS_REPLY_INTEGER) ? rep->integer : -2;
        rc = !rep ? -ENOTCONN : v == 1 ? 1 : v == -1 ? -ENOENT : v == 0 ? 0 : -EIO;
        if (rep)
            freeReplyObject(rep);
        if (rc == 0) {
            int ended = redis_job_end(&r->req, &r->cfg, id, "cancelled", NULL);
            rc = ended < 0 ? -ENOTCONN : 0; /* the client retries, as when Redis is down */
            if (rc == 0)
                read_info(r, id, info);
        }
    }
    ms_mutex_unlock(&r->req_lock);
    return rc;
}
