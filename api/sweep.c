/* sweep.c - see sweep.h. */
#include "sweep.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "../model/divergence.h"
#include "handler.h"

static const char *const metric_names[SWEEP_METRIC_COUNT] = {
    "final_position", "max_position", "max_heading", "final_wheel_speed",
};

const char *sweep_metric_name(sweep_metric m)
{
    return (unsigned)m < SWEEP_METRIC_COUNT ? metric_names[m] : NULL;
}

void sweep_free(sweep *s)
{
    if (!s)
        return;
    cJSON_Delete(s->base);
    free(s->grid);
    for (int i = 0; i < SWEEP_MAX_PARAMETERS; i++)
        free(s->axis[i]);
    memset(s, 0, sizeof *s);
}

/* Resolves an RFC 6901 pointer to the number it names, creating a missing
 * last member of an object (and missing objects on the way).  NULL if the
 * pointer does not lead to a number. */
static cJSON *pointer_target(cJSON *root, const char *ptr)
{
    if (ptr[0] != '/')
        return NULL;
    cJSON *cur = root;
    const char *p = ptr + 1;
    for (;;) {
        char tok[128];
        size_t n = 0;
        for (; *p && *p != '/'; p++) {
            char c = *p;
            if (c == '~') {
                if (p[1] == '0') c = '~';
                else if (p[1] == '1') c = '/';
                else return NULL;
                p++;
            }
            if (n + 1 >= sizeof tok)
                return NULL;
            tok[n++] = c;
        }
        tok[n] = '\0';
        const int last = *p == '\0';
        cJSON *next = NULL;
        if (cJSON_IsArray(cur)) {
            char *end;
            long i = strtol(tok, &end, 10);
            if (n == 0 || *end || i < 0 || (tok[0] == '0' && n > 1))
                return NULL;
            next = cJSON_GetArrayItem(cur, (int)i);
        } else if (cJSON_IsObject(cur)) {
            next = cJSON_GetObjectItemCaseSensitive(cur, tok);
            if (!next) {
                next = last ? cJSON_CreateNumber(0) : cJSON_CreateObject();
                if (!next || !cJSON_AddItemToObject(cur, tok, next)) {
                    cJSON_Delete(next);
                    return NULL;
                }
            }
        }
        if (!next)
            return NULL;
        if (last)
            return cJSON_IsNumber(next) ? next : NULL;
        cur = next;
        p++;
    }
}

static int param_fail(api_error *err, int i, const char *code, const char *msg)
{
    char field[48];
    snprintf(field, sizeof field, "parameters[%d]", i);
    api_error_set(err, 422, code, field, "parameters[%d]: %s", i, msg);
    return -EINVAL;
}

/* v to 15 significant digits: -0.06, not -0.060000000000000005, on a grid
 * from -0.1 to 0.1 (the page rounds its axes the same way). */
static double round15(double v)
{
    char buf[32];
    snprintf(buf, sizeof buf, "%.15g", v);
    return strtod(buf, NULL);
}

static int decode_axis(const cJSON *p, int i, sweep *s, api_error *err)
{
    if (!cJSON_IsObject(p))
        return param_fail(err, i, "invalid_type", "each parameter must be an object");
    for (const cJSON *c = p->child; c; c = c->next)
        if (strcmp(c->string, "path") && strcmp(c->string, "from") && strcmp(c->string, "to") &&
            strcmp(c->string, "steps") && strcmp(c->string, "values"))
            return param_fail(err, i, "unknown_field", "fields are path, and from/to/steps or values");
    const cJSON *path = cJSON_GetObjectItemCaseSensitive(p, "path");
    if (!cJSON_IsString(path) || path->valuestring[0] != '/' || strlen(path->valuestring) >= sizeof s->paths[0])
        return param_fail(err, i, "invalid_value", "path must be a JSON Pointer such as /torques/values/0");
    snprintf(s->paths[i], sizeof s->paths[i], "%s", path->valuestring);
    const cJSON *values = cJSON_GetObjectItemCaseSensitive(p, "values");
    const cJSON *from = cJSON_GetObjectItemCaseSensitive(p, "from"), *to = cJSON_GetObjectItemCaseSensitive(p, "to"),
                *steps = cJSON_GetObjectItemCaseSensitive(p, "steps");
    if (values && (from || to || steps))
        return param_fail(err, i, "invalid_value", "give either values or from/to/steps, not both");
    if (values) {
        int n = cJSON_GetArraySize(values);
        if (!cJSON_IsArray(values) || n < 1 || n > 1000)
            return param_fail(err, i, "invalid_value", "values must be an array of 1 to 1000 numbers");
        s->n[i] = (size_t)n;
        s->axis[i] = malloc((size_t)n * sizeof(double));
        if (!s->axis[i])
            return -ENOMEM;
        int k = 0;
        for (const cJSON *c = values->child; c; c = c->next, k++) {
            if (!cJSON_IsNumber(c) || !isfinite(c->valuedouble))
                return param_fail(err, i, "invalid_value", "values must be finite numbers");
            s->axis[i][k] = c->valuedouble;
        }
        return 0;
    }
    if (!cJSON_IsNumber(from) || !cJSON_IsNumber(to) || !cJSON_IsNumber(steps) || !isfinite(from->valuedouble) ||
        !isfinite(to->valuedouble) || steps->valuedouble != floor(steps->valuedouble) ||
        steps->valuedouble < 2 || steps->valuedouble > 1000)
        return param_fail(err, i, "invalid_value", "from and to must be finite numbers and steps a whole number 2..1000");
    s->n[i] = (size_t)steps->valuedouble;
    s->axis[i] = malloc(s->n[i] * sizeof(double));
    if (!s->axis[i])
        return -ENOMEM;
    for (size_t k = 0; k < s->n[i]; k++)
        s->axis[i][k] = k + 1 == s->n[i] ? to->valuedouble
                                         : round15(from->valuedouble + (to->valuedouble - from->valuedouble) *
                                                                           (double)k / (double)(s->n[i] - 1));
    return 0;
}

/* Point k's request.  Returns 0, -ENOENT (a path leads to no number;
 * *err names the parameter), -EINVAL (*err is the decoder's, naming the
 * request field) or -ENOMEM. */
static int build_point(const sweep *s, size_t k, api_request *out, api_error *err)
{
    memset(out, 0, sizeof *out);
    cJSON *point = cJSON_Duplicate(s->base, 1);
    if (!point) {
        api_error_set(err, 500, "internal", NULL, "out of memory");
        return -ENOMEM;
    }
    const size_t idx[SWEEP_MAX_PARAMETERS] = {k / s->n[1], k % s->n[1]};
    for (int i = 0; i < s->nparams; i++) {
        cJSON *target = pointer_target(point, s->paths[i]);
        if (!target) {
            cJSON_Delete(point);
            param_fail(err, i, "invalid_value", "path does not lead to a number in base");
            return -ENOENT;
        }
        cJSON_SetNumberValue(target, s->axis[i][idx[i]]);
    }
    int rc = api_request_decode_tree(point, API_COMPARE, &s->limits, out, err);
    cJSON_Delete(point);
    return rc;
}

/* Whether the base alone (no value set) fails to decode; *err then says why. */
static int base_invalid(const sweep *s, api_error *err)
{
    api_request req;
    int rc = api_request_decode_tree(s->base, API_COMPARE, &s->limits, &req, err);
    api_request_free(&req);
    return rc != 0;
}

int sweep_point_request(const sweep *s, size_t k, api_request *out, api_error *err)
{
    api_error e;
    int rc = build_point(s, k, out, &e);
    if (rc == -ENOENT || rc == -EINVAL) {
        api_error_set(err, 422, e.code, "parameters", "at point %zu of the grid: %s", k, e.message);
        return -EINVAL;
    }
    if (rc != 0)
        *err = e;
    else
        out->sim.solver.cancel = s->cancel;
    return rc;
}

int sweep_decode(const char *body, size_t len, const api_limits *lim, size_t max_points, sweep *out,
                 api_error *err)
{
    memset(out, 0, sizeof *out);
    size_t bad;
    if (len == 0 || api_text_check(body, len, &bad) != 0) {
        api_error_set(err, 400, "invalid_json", NULL, "the request body must be non-empty UTF-8 JSON text");
        return -EINVAL;
    }
    char *copy = malloc(len + 1);
    if (!copy)
        return -ENOMEM;
    memcpy(copy, body, len);
    copy[len] = '\0';
    const char *end = NULL;
    cJSON *root = cJSON_ParseWithLengthOpts(copy, len, &end, 0);
    int rc = 0;
    if (!root) {
        api_error_set(err, 400, "invalid_json", NULL, "the request body is not valid JSON (error near byte %zu)",
                      end ? (size_t)(end - copy) : 0);
        rc = -EINVAL;
        goto cleanup;
    }
    if (!cJSON_IsObject(root)) {
        api_error_set(err, 422, "invalid_type", NULL, "the sweep must be a JSON object");
        rc = -EINVAL;
        goto cleanup;
    }
    for (const cJSON *c = root->child; c; c = c->next)
        if (strcmp(c->string, "base") && strcmp(c->string, "parameters") && strcmp(c->string, "metric")) {
            api_error_set(err, 422, "unknown_field", c->string, "%s is not a field of a sweep", c->string);
            rc = -EINVAL;
            goto cleanup;
        }
    cJSON *base = cJSON_GetObjectItemCaseSensitive(root, "base");
    const cJSON *params = cJSON_GetObjectItemCaseSensitive(root, "parameters");
    const cJSON *metric = cJSON_GetObjectItemCaseSensitive(root, "metric");
    if (!base) {
        api_error_set(err, 422, "missing_field", "base", "base (a compare request) is required");
        rc = -EINVAL;
        goto cleanup;
    }
    if (!cJSON_IsObject(base)) {
        api_error_set(err, 422, "invalid_type", "base", "base must be a compare request (a JSON object)");
        rc = -EINVAL;
        goto cleanup;
    }
    out->metric = SWEEP_FINAL_POSITION;
    if (metric) {
        int found = 0;
        for (int m = 0; m < SWEEP_METRIC_COUNT; m++)
            if (cJSON_IsString(metric) && strcmp(metric->valuestring, metric_names[m]) == 0)
                out->metric = (sweep_metric)m, found = 1;
        if (!found) {
            api_error_set(err, 422, "invalid_value", "metric",
                          "metric must be final_position, max_position, max_heading or final_wheel_speed");
            rc = -EINVAL;
            goto cleanup;
        }
    }
    int np = cJSON_IsArray(params) ? cJSON_GetArraySize(params) : -1;
    if (np < 1 || np > SWEEP_MAX_PARAMETERS) {
        api_error_set(err, 422, "invalid_value", "parameters", "parameters must be an array of one or two parameters");
        rc = -EINVAL;
        goto cleanup;
    }
    out->nparams = np;
    out->n[1] = 1;
    for (int i = 0; i < np; i++)
        if ((rc = decode_axis(cJSON_GetArrayItem(params, i), i, out, err)) != 0)
            goto cleanup;
    out->points = out->n[0] * out->n[1];
    if (out->points > max_points) {
        api_error_set(err, 422, "limit_exceeded", "parameters", "the sweep has %zu points; the limit is %zu",
                      out->points, max_points);
        rc = -EINVAL;
        goto cleanup;
    }
    {
        size_t checks = out->n[0] + (np > 1 ? out->n[1] : 0);
        if (len > SWEEP_MAX_DECODE_BYTES / checks) {
            api_error_set(err, 422, "limit_exceeded", "base",
                          "a base of %zu bytes is too large to sweep over %zu values", len, checks);
            rc = -EINVAL;
            goto cleanup;
        }
    }
    out->base = cJSON_DetachItemViaPointer(root, base);
    out->limits = *lim;
    /* the base, then every value of each axis with the other at its first */
    for (int i = 0; i < np; i++)
        for (size_t v = 0; v < out->n[i]; v++) {
            if (i == 1 && v == 0)
                continue; /* point 0 again */
            size_t k = i == 0 ? v * out->n[1] : v;
            api_request req;
            api_error perr;
            rc = build_point(out, k, &req, &perr);
            if (rc == 0 && k == 0) {
                out->model_count = req.model_count;
                memcpy(out->models, req.models, sizeof out->models);
            }
            api_request_free(&req);
            if (rc == -ENOMEM)
                goto cleanup;
            if (rc == -ENOENT) {
                *err = perr;
                rc = -EINVAL;
            } else if (rc != 0 && k == 0 && base_invalid(out, &perr)) {
                api_error_set(err, perr.status, perr.code, perr.field, "base: %s", perr.message);
            } else if (rc != 0) {
                api_error_set(err, 422, perr.code, "parameters", "parameters[%d] = %g: %s", i,
                              out->axis[i][v], perr.message);
            }
            if (rc != 0)
                goto cleanup;
        }
    out->grid = malloc((size_t)(out->model_count - 1) * out->points * sizeof(double));
    if (!out->grid) {
        rc = -ENOMEM;
        goto cleanup;
    }
    for (size_t k = 0; k < (size_t)(out->model_count - 1) * out->points; k++)
        out->grid[k] = NAN;
cleanup:
    cJSON_Delete(root);
    free(copy);
    if (rc != 0) {
        if (rc == -ENOMEM)
            api_error_set(err, 500, "internal", NULL, "out of memory");
        sweep_free(out);
    }
    return rc;
}

static double metric_of(sweep_metric m, const sim_result *ref, const sim_result *other, const divergence *d)
{
    switch (m) {
    case SWEEP_MAX_POSITION: return d->max_position;
    case SWEEP_MAX_HEADING: return d->max_heading;
    case SWEEP_FINAL_WHEEL_SPEED: {
        double w = 0;
        for (int i = 0; i < 4; i++)
            w = fmax(w, fabs(sim_result_series(other, (sim_series)(SIM_W1 + i))[other->samples - 1] -
                             sim_result_series(ref, (sim_series)(SIM_W1 + i))[ref->samples - 1]));
        return w;
    }
    case SWEEP_FINAL_POSITION:
    default: return d->final_position;
    }
}

int sweep_run_point(sweep *s, size_t k, api_error *err)
{
    sim_result runs[DYN_MODEL_COUNT];
    memset(runs, 0, sizeof runs);
    api_request req;
    int rc = sweep_point_request(s, k, &req, err);
    if (rc == 0)
        rc = api_run_all(&req, runs, err);
    api_request_free(&req);
    for (int i = 1; rc == 0 && i < s->model_count; i++) {
        divergence d;
        rc = divergence_compute(&runs[0], &runs[i], &d);
        if (rc == 0)
            s->grid[(size_t)(i - 1) * s->points + k] = metric_of(s->metric, &runs[0], &runs[i], &d);
        else
            api_error_set(err, 500, "internal", NULL, "divergence failed");
        divergence_free(&d);
    }
    for (int i = 0; i < DYN_MODEL_COUNT; i++)
        sim_result_free(&runs[i]);
    return rc;
}

int sweep_write_json(outbuf *b, const sweep *s)
{
    outbuf_puts(b, "{\"reference\":");
    outbuf_json_string(b, dyn_model_name(s->models[0]));
    outbuf_puts(b, ",\"metric\":");
    outbuf_json_string(b, metric_names[s->metric]);
    outbuf_puts(b, ",\"parameters\":[");
    for (int i = 0; i < s->nparams; i++) {
        if (i)
            outbuf_putc(b, ',');
        outbuf_json_string(b, s->paths[i]);
    }
    outbuf_puts(b, "],\"axes\":[");
    for (int i = 0; i < s->nparams; i++) {
        outbuf_puts(b, i ? ",[" : "[");
        outbuf_doubles(b, s->axis[i], s->n[i], ',', 0);
        outbuf_putc(b, ']');
    }
    outbuf_puts(b, "],\"grid\":{");
    for (int m = 1; m < s->model_count; m++) {
        outbuf_printf(b, "%s\"%s\":[", m > 1 ? "," : "", dyn_model_name(s->models[m]));
        for (size_t r = 0; r < s->n[0]; r++) {
            outbuf_puts(b, r ? ",[" : "[");
            outbuf_doubles(b, s->grid + (size_t)(m - 1) * s->points + r * s->n[1], s->n[1], ',', 0);
            outbuf_putc(b, ']');
        }
        outbuf_putc(b, ']');
    }
    outbuf_puts(b, "}}");
    return outbuf_failed(b) ? -ENOMEM : 0;
}
