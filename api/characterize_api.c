/* characterize_api.c - see characterize_api.h. */
#include "characterize_api.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <string.h>

#include <cjson/cJSON.h>

#include "json_parse.h"
#include "outbuf.h"

static int bad(api_error *err, const char *code, const char *field, const char *msg)
{
    api_error_set(err, 422, code, field, "%s %s", field, msg);
    return -EINVAL;
}

static const char *const top_keys[] = {"models", "robot", "drive", "solver", "tests", NULL};

static int check_top(const cJSON *root, api_error *err)
{
    if (!cJSON_IsObject(root)) {
        api_error_set(err, 422, "invalid_type", "", "the request body must be a JSON object");
        return -EINVAL;
    }
    for (const cJSON *c = root->child; c; c = c->next) {
        int known = 0;
        for (int k = 0; top_keys[k]; k++)
            known |= strcmp(c->string, top_keys[k]) == 0;
        if (!known)
            return bad(err, "unknown_field", c->string,
                       "is not a field of a characterisation (models, robot, drive, solver, tests)");
    }
    if (!cJSON_GetObjectItemCaseSensitive(root, "drive")) {
        api_error_set(err, 422, "missing_field", "drive", "drive (with a motor) is required");
        return -EINVAL;
    }
    return 0;
}

static int decode_models(const cJSON *arr, api_request *req, api_error *err)
{
    req->model_count = DYN_MODEL_COUNT;
    for (int m = 0; m < DYN_MODEL_COUNT; m++)
        req->models[m] = (dyn_model)m;
    if (!arr)
        return 0;
    if (!cJSON_IsArray(arr))
        return bad(err, "invalid_type", "models", "must be an array of model names");
    const int n = cJSON_GetArraySize(arr);
    if (n < 1 || n > DYN_MODEL_COUNT)
        return bad(err, "invalid_value", "models", "must name 1 to 3 different models");
    int i = 0;
    for (const cJSON *c = arr->child; c; c = c->next, i++) {
        char f[32];
        snprintf(f, sizeof f, "models[%d]", i);
        if (!cJSON_IsString(c) || dyn_model_parse(c->valuestring, &req->models[i]) != 0)
            return bad(err, "invalid_value", f,
                       "must be one of exact, approximate, approximate_nonholonomic");
        for (int k = 0; k < i; k++)
            if (req->models[k] == req->models[i])
                return bad(err, "invalid_value", f, "repeats a model already listed");
    }
    req->model_count = n;
    return 0;
}

/* tests: each optional, positive, bounded so that one test's samples stay
 * within the request limit on samples. */
static int decode_tests(const cJSON *obj, const api_limits *lim, char_options *o, api_error *err)
{
    char_options_default(o);
    if (!obj)
        return 0;
    if (!cJSON_IsObject(obj))
        return bad(err, "invalid_type", "tests", "must be an object");
    static const char *const names[] = {"ramp_rate", "ramp_time", "step_voltage", "step_time",
                                        "sample_rate"};
    static const double hi[] = {100, 600, 1e4, 600, 1e5};
    double *dst[] = {&o->ramp_rate, &o->ramp_time, &o->step_voltage, &o->step_time, &o->sample_rate};
    for (const cJSON *c = obj->child; c; c = c->next) {
        char f[64];
        snprintf(f, sizeof f, "tests.%s", c->string);
        int k = 0;
        while (k < 5 && strcmp(c->string, names[k]) != 0)
            k++;
        if (k == 5)
            return bad(err, "unknown_field", f,
                       "is not a test setting (ramp_rate, ramp_time, step_voltage, step_time, sample_rate)");
        if (!cJSON_IsNumber(c))
            return bad(err, "invalid_type", f, "must be a number");
        if (!(c->valuedouble > 0.0 && c->valuedouble <= hi[k]))
            return bad(err, "invalid_value", f, "must be positive and within its bound (openapi.json)");
        *dst[k] = c->valuedouble;
    }
    if (fmax(o->ramp_time, o->step_time) * o->sample_rate + 1 > (double)lim->max_samples)
        return bad(err, "limit_exceeded", "tests.sample_rate",
                   "times the longer test's time gives more samples than the request limit");
    return 0;
}

/* The robot, drive and solver through request.h: a simulate request built
 * from them (with a zero voltage if the drive names no input). */
static int decode_physics(const cJSON *root, const api_limits *lim, api_request *req,
                          api_error *err)
{
    cJSON *sim = cJSON_CreateObject();
    const char *keys[] = {"robot", "drive", "solver"};
    int ok = sim && cJSON_AddNumberToObject(sim, "t_end", 1.0);
    for (int k = 0; ok && k < 3; k++) {
        const cJSON *it = cJSON_GetObjectItemCaseSensitive(root, keys[k]);
        cJSON *copy = it ? cJSON_Duplicate(it, 1) : NULL;
        ok = !it || (copy && cJSON_AddItemToObject(sim, keys[k], copy));
    }
    cJSON *drive = ok ? cJSON_GetObjectItemCaseSensitive(sim, "drive") : NULL;
    if (ok && cJSON_IsObject(drive) && !cJSON_GetObjectItemCaseSensitive(drive, "voltage") &&
        !cJSON_GetObjectItemCaseSensitive(drive, "command")) {
        cJSON *v = cJSON_AddObjectToObject(drive, "voltage");
        const double zeros[4] = {0, 0, 0, 0};
        ok = v && cJSON_AddStringToObject(v, "type", "constant") &&
             cJSON_AddItemToObject(v, "values", cJSON_CreateDoubleArray(zeros, 4));
    }
    int rc = -ENOMEM;
    if (ok) {
        const int models = req->model_count;
        dyn_model list[DYN_MODEL_COUNT];
        memcpy(list, req->models, sizeof list);
        rc = api_request_decode_tree(sim, API_SIMULATE, lim, req, err);
        req->model_count = models;
        memcpy(req->models, list, sizeof list);
    } else {
        api_error_set(err, 500, "internal", NULL, "out of memory");
    }
    cJSON_Delete(sim);
    return rc;
}

int api_characterize_decode(const char *body, size_t len, const api_limits *lim,
                            api_characterize *out, api_error *err)
{
    memset(out, 0, sizeof *out);
    sim_request_init(&out->req.sim);
    cJSON *root = NULL;
    int rc = api_json_parse(body, len, "request body", &root, err);
    if (rc == 0)
        rc = check_top(root, err);
    if (rc == 0)
        rc = decode_models(cJSON_GetObjectItemCaseSensitive(root, "models"), &out->req, err);
    if (rc == 0)
        rc = decode_tests(cJSON_GetObjectItemCaseSensitive(root, "tests"), lim, &out->tests, err);
    if (rc == 0) {
        sim_request_free(&out->req.sim);
        rc = decode_physics(root, lim, &out->req, err);
        /* six runs per model share the request's deadline */
        out->req.sim.solver.max_wall_s /= 2 * CHAR_DIRECTION_COUNT;
        /* what one run holds, for the server's memory budget and estimates */
        out->req.sim.t_end = fmax(out->tests.ramp_time, out->tests.step_time);
        out->req.sim.samples = (size_t)ceil(out->req.sim.t_end * out->tests.sample_rate) + 1;
    }
    cJSON_Delete(root);
    return rc;
}

void api_characterize_free(api_characterize *c)
{
    if (c)
        api_request_free(&c->req);
}

int api_characterize_model(const api_characterize *c, int i, char_result *out, api_error *err)
{
    sim_error se;
    const int rc = characterize_model(&c->req.sim, c->req.models[i], &c->tests, out, &se);
    if (rc != 0)
        api_error_from_sim(err, rc, se.message);
    return rc;
}

static void put_number(outbuf *b, const char *key, double v, int comma)
{
    outbuf_printf(b, "%s\"%s\":", comma ? "," : "", key);
    outbuf_double(b, v, 0);
}

int api_characterize_encode(const api_characterize *c, const char_result *res, api_response *out)
{
    outbuf b;
    outbuf_init(&b, 0);
    outbuf_puts(&b, "{\"models\":{");
    for (int i = 0; i < c->req.model_count; i++) {
        outbuf_printf(&b, "%s\"%s\":{", i ? "," : "", dyn_model_name(c->req.models[i]));
        for (int d = 0; d < CHAR_DIRECTION_COUNT; d++) {
            const char_fit *f = &res[i].fit[d];
            outbuf_printf(&b, "%s\"%s\":{", d ? "," : "", char_direction_name((char_direction)d));
            put_number(&b, "kS", f->kS, 0);
            put_number(&b, "kV", f->kV, 1);
            put_number(&b, "kA", f->kA, 1);
            put_number(&b, "r2", f->r2, 1);
            outbuf_printf(&b, ",\"points\":%zu}", f->points);
        }
        outbuf_putc(&b, '}');
    }
    outbuf_puts(&b, "},\"units\":{\"forward\":{\"kS\":\"V\",\"kV\":\"V s/m\",\"kA\":\"V s^2/m\"},"
                    "\"strafe\":{\"kS\":\"V\",\"kV\":\"V s/m\",\"kA\":\"V s^2/m\"},"
                    "\"rotation\":{\"kS\":\"V\",\"kV\":\"V s/rad\",\"kA\":\"V s^2/rad\"}},\"tests\":{");
    put_number(&b, "ramp_rate", c->tests.ramp_rate, 0);
    put_number(&b, "ramp_time", c->tests.ramp_time, 1);
    put_number(&b, "step_voltage", c->tests.step_voltage, 1);
    put_number(&b, "step_time", c->tests.step_time, 1);
    put_number(&b, "sample_rate", c->tests.sample_rate, 1);
    outbuf_puts(&b, "}}");
    out->status = 200;
    out->code[0] = '\0';
    out->content_type = "application/json";
    out->body = outbuf_steal(&b, &out->len);
    return out->body ? 0 : -ENOMEM;
}

int api_characterize_handle(const char *body, size_t len, const api_limits *lim,
                            api_response *out)
{
    memset(out, 0, sizeof *out);
    api_characterize c;
    api_error err;
    char_result res[DYN_MODEL_COUNT];
    int rc = api_characterize_decode(body, len, lim, &c, &err);
    for (int i = 0; rc == 0 && i < c.req.model_count; i++)
        rc = api_characterize_model(&c, i, &res[i], &err);
    if (rc == 0 && (rc = api_characterize_encode(&c, res, out)) != 0)
        api_error_set(&err, 500, "internal", NULL, "out of memory while encoding");
    if (rc != 0)
        rc = api_encode_error(&err, out);
    api_characterize_free(&c);
    return rc;
}
