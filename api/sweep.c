/* sweep.c - see sweep.h. */
#include "sweep.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "../model/divergence.h"
#include "handler.h"
#include "json_parse.h"
#include "request_cost.h"
#include "sweep_error.h"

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

/* An RFC 6901 array index: "0" or a digit 1-9 followed by digits (no sign,
 * space, or leading zero; "-", past the end, names no element here), below
 * `size`.  Returns 0 with *out, or -1. */
static int array_index(const char *tok, size_t size, size_t *out)
{
    if (tok[0] == '\0' || (tok[0] == '0' && tok[1] != '\0'))
        return -1;
    size_t v = 0;
    for (const char *c = tok; *c; c++) {
        if (*c < '0' || *c > '9')
            return -1;
        if (v >= size) /* already past the end: stop before it can overflow */
            return -1;
        v = v * 10 + (size_t)(*c - '0');
    }
    if (v >= size)
        return -1;
    *out = v;
    return 0;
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
            size_t i;
            if (array_index(tok, (size_t)cJSON_GetArraySize(cur), &i) != 0)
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
    else {
        out->sim.solver.cancel = s->cancel;
        out->sim.solver.yield = s->yield;
        out->sim.solver.yield_ctx = s->yield_ctx;
    }
    return rc;
}

/* 1 if obj has two members with the same name (cJSON keeps both). */
static int has_duplicate_key(const cJSON *obj)
{
    for (const cJSON *a = obj->child; a; a = a->next)
        for (const cJSON *b = a->next; b; b = b->next)
            if (strcmp(a->string, b->string) == 0)
                return 1;
    return 0;
}

static int fail(api_error *err, const char *code, const char *field, const char *msg)
{
    api_error_set(err, 422, code, field, "%s", msg);
    return -EINVAL;
}

/* The sweep object's own fields; *base is set to its base. */
static int decode_fields(cJSON *root, sweep *out, cJSON **base, api_error *err)
{
    if (!cJSON_IsObject(root))
        return fail(err, "invalid_type", NULL, "the sweep must be a JSON object");
    for (const cJSON *c = root->child; c; c = c->next)
        if (strcmp(c->string, "base") && strcmp(c->string, "parameters") && strcmp(c->string, "metric")) {
            api_error_set(err, 422, "unknown_field", c->string, "%s is not a field of a sweep", c->string);
            return -EINVAL;
        }
    if (has_duplicate_key(root))
        return fail(err, "invalid_value", NULL, "the sweep gives a field twice");
    *base = cJSON_GetObjectItemCaseSensitive(root, "base");
    if (!*base)
        return fail(err, "missing_field", "base", "base (a compare request) is required");
    if (!cJSON_IsObject(*base))
        return fail(err, "invalid_type", "base", "base must be a compare request (a JSON object)");
    const cJSON *metric = cJSON_GetObjectItemCaseSensitive(root, "metric");
    out->metric = SWEEP_FINAL_POSITION;
    if (!metric)
        return 0;
    for (int m = 0; m < SWEEP_METRIC_COUNT; m++)
        if (cJSON_IsString(metric) && strcmp(metric->valuestring, metric_names[m]) == 0) {
            out->metric = (sweep_metric)m;
            return 0;
        }
    return fail(err, "invalid_value", "metric",
                "metric must be final_position, max_position, max_heading or final_wheel_speed");
}

/* The axes, each path once; then the point count against max_points. */
static int decode_parameters(const cJSON *params, size_t max_points, sweep *out, api_error *err)
{
    int np = cJSON_IsArray(params) ? cJSON_GetArraySize(params) : -1;
    if (np < 1 || np > SWEEP_MAX_PARAMETERS)
        return fail(err, "invalid_value", "parameters", "parameters must be an array of one or two parameters");
    out->nparams = np;
    out->n[1] = 1;
    for (int i = 0; i < np; i++) {
        const cJSON *p = cJSON_GetArrayItem(params, i);
        if (cJSON_IsObject(p) && has_duplicate_key(p))
            return param_fail(err, i, "invalid_value", "a field is given twice");
        int rc = decode_axis(p, i, out, err);
        if (rc != 0)
            return rc;
        if (i > 0 && strcmp(out->paths[i], out->paths[0]) == 0)
            return param_fail(err, i, "invalid_value", "the same path as parameters[0]");
    }
    out->points = out->n[0] * out->n[1];
    if (out->points > max_points) {
        api_error_set(err, 422, "limit_exceeded", "parameters", "the sweep has %zu points; the limit is %zu",
                      out->points, max_points);
        return -EINVAL;
    }
    return 0;
}

/* Point k built and decoded once to validate it; point 0 also gives the
 * sweep its models.  Errors name the base or the parameter at fault. */
static int validate_point(sweep *s, int i, size_t v, api_error *err)
{
    size_t k = i == 0 ? v * s->n[1] : v;
    api_request req;
    api_error perr;
    int rc = build_point(s, k, &req, &perr);
    if (rc == 0 && k == 0) {
        s->model_count = req.model_count;
        memcpy(s->models, req.models, sizeof s->models);
    }
    api_request_free(&req);
    if (rc == -ENOMEM || rc == 0)
        return rc;
    if (rc == -ENOENT)
        *err = perr;
    else if (k == 0 && base_invalid(s, &perr))
        api_error_set(err, perr.status, perr.code, perr.field, "base: %s", perr.message);
    else {
        char field[32];
        snprintf(field, sizeof field, "parameters[%d]", i);
        api_error_set(err, 422, perr.code, field, "parameters[%d] = %g: %s", i, s->axis[i][v], perr.message);
    }
    return -EINVAL;
}

/* The base, then every value of each axis with the other at its first:
 * (n[0] + n[1] - 1) decodes of a body of len bytes, bounded. */
static int validate_axes(sweep *s, size_t len, api_error *err)
{
    size_t checks = s->n[0] + (s->nparams > 1 ? s->n[1] : 0);
    if (len > SWEEP_MAX_DECODE_BYTES / checks) {
        api_error_set(err, 422, "limit_exceeded", "base", "a base of %zu bytes is too large to sweep over %zu values",
                      len, checks);
        return -EINVAL;
    }
    for (int i = 0; i < s->nparams; i++)
        for (size_t v = 0; v < s->n[i]; v++) {
            if (i == 1 && v == 0)
                continue; /* point 0 again */
            int rc = validate_point(s, i, v, err);
            if (rc != 0)
                return rc;
        }
    return 0;
}

size_t sweep_slots(const sweep *s)
{
    return 2 * (size_t)(s->model_count - 1);
}

static int alloc_grid(sweep *s)
{
    const size_t cells = sweep_slots(s) * s->points;
    s->grid = malloc(cells * sizeof(double));
    if (!s->grid)
        return -ENOMEM;
    for (size_t k = 0; k < cells; k++)
        s->grid[k] = NAN;
    return 0;
}

static int decode(const char *body, size_t len, const api_limits *lim, size_t max_points, int validate,
                  sweep *out, api_error *err)
{
    memset(out, 0, sizeof *out);
    size_t bad;
    if (len == 0 || api_text_check(body, len, &bad) != 0) {
        api_error_set(err, 400, "invalid_json", NULL, "the request body must be non-empty UTF-8 JSON text");
        return -EINVAL;
    }
    cJSON *root, *base = NULL;
    int rc = api_json_parse(body, len, "request body", &root, err);
    if (rc != 0)
        return rc;
    rc = decode_fields(root, out, &base, err);
    if (rc == 0)
        rc = decode_parameters(cJSON_GetObjectItemCaseSensitive(root, "parameters"), max_points, out, err);
    if (rc == 0) {
        out->base = cJSON_DetachItemViaPointer(root, base);
        out->limits = *lim;
        /* trusted: point 0 alone, which also gives the sweep its models */
        rc = validate ? validate_axes(out, len, err) : validate_point(out, 0, 0, err);
    }
    if (rc == 0)
        rc = alloc_grid(out);
    cJSON_Delete(root);
    if (rc != 0) {
        if (rc == -ENOMEM)
            api_error_set(err, 500, "internal", NULL, "out of memory");
        sweep_free(out);
    }
    return rc;
}

int sweep_decode(const char *body, size_t len, const api_limits *lim, size_t max_points, sweep *out,
                 api_error *err)
{
    return decode(body, len, lim, max_points, 1, out, err);
}

int sweep_decode_trusted(const char *body, size_t len, const api_limits *lim, size_t max_points, sweep *out,
                         api_error *err)
{
    return decode(body, len, lim, max_points, 0, out, err);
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

static const sweep_quantity metric_quantity[SWEEP_METRIC_COUNT] = {
    SWEEP_Q_FINAL_R, SWEEP_Q_MAX_R, SWEEP_Q_PSI, SWEEP_Q_FINAL_W,
};

int sweep_run_point(sweep *s, size_t k, api_error *err)
{
    sim_result runs[DYN_MODEL_COUNT];
    memset(runs, 0, sizeof runs);
    api_request req;
    int rc = sweep_point_request(s, k, &req, err);
    if (rc == 0)
        rc = api_run_all(&req, runs, err);
    for (int i = 1; rc == 0 && i < s->model_count; i++) {
        divergence d;
        rc = divergence_compute(&runs[0], &runs[i], &d);
        if (rc == 0)
            s->grid[(size_t)(i - 1) * s->points + k] = metric_of(s->metric, &runs[0], &runs[i], &d);
        else
            api_error_set(err, 500, "internal", NULL, "divergence failed");
        divergence_free(&d);
    }
    double values[DYN_MODEL_COUNT], bars[DYN_MODEL_COUNT];
    for (int i = 1; rc == 0 && i < s->model_count; i++)
        values[i - 1] = s->grid[(size_t)(i - 1) * s->points + k];
    if (rc == 0)
        rc = sweep_cell_errors(&req, runs, metric_quantity[s->metric], values, bars, err);
    for (int i = 1; rc == 0 && i < s->model_count; i++)
        s->grid[(size_t)(s->model_count - 2 + i) * s->points + k] = bars[i - 1];
    api_request_free(&req);
    for (int i = 0; i < DYN_MODEL_COUNT; i++)
        sim_result_free(&runs[i]);
    return rc;
}

size_t sweep_decode_cost_bytes(size_t len)
{
    return len * SWEEP_DECODE_BYTES_PER_BYTE;
}

size_t sweep_json_bound_bytes(size_t points)
{
    const size_t per_point = (2 * (DYN_MODEL_COUNT - 1) + 2) * 26 + 2 * (2 * (DYN_MODEL_COUNT - 1));
    return 4096 + points * per_point; /* 4096: the names, paths and brackets around the grid */
}

size_t sweep_point_cost_bytes(const sweep *s, size_t k)
{
    api_request req;
    api_error e;
    size_t bytes = 0;
    if (sweep_point_request(s, k, &req, &e) == 0)
        bytes = api_request_solve_bytes(&req) + sweep_cell_errors_bytes(&req, metric_quantity[s->metric]);
    api_request_free(&req);
    return bytes;
}

/* "name":{model: [[row]...], ...} of the slots from `first` on. */
static void write_cells(outbuf *b, const sweep *s, const char *name, size_t first)
{
    outbuf_printf(b, "\"%s\":{", name);
    for (int m = 1; m < s->model_count; m++) {
        outbuf_printf(b, "%s\"%s\":[", m > 1 ? "," : "", dyn_model_name(s->models[m]));
        for (size_t r = 0; r < s->n[0]; r++) {
            outbuf_puts(b, r ? ",[" : "[");
            outbuf_doubles(b, s->grid + (first + (size_t)(m - 1)) * s->points + r * s->n[1], s->n[1], ',', 0);
            outbuf_putc(b, ']');
        }
        outbuf_putc(b, ']');
    }
    outbuf_putc(b, '}');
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
    outbuf_puts(b, "],");
    write_cells(b, s, "grid", 0);
    outbuf_putc(b, ',');
    write_cells(b, s, "error", (size_t)(s->model_count - 1));
    outbuf_putc(b, '}');
    return outbuf_failed(b) ? -ENOMEM : 0;
}

unsigned long long sweep_base_key(const sweep *s)
{
    char *text = s->base ? cJSON_PrintUnformatted(s->base) : NULL;
    if (!text)
        return 0;
    unsigned long long h = 14695981039346656037ull;
    for (const char *c = text; *c; c++)
        h = (h ^ (unsigned char)*c) * 1099511628211ull;
    cJSON_free(text);
    return h ? h : 1;
}
