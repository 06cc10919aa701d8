/* handler.c - see handler.h. */
#include "handler.h"
#include "../model/bulk.h"

#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "../model/invariant.h"
#include "response.h"

int api_run_model(const api_request *req, int i, sim_result *result, api_error *err)
{
    sim_error se;
    int rc = sim_run(&req->sim, req->models[i], result, &se);
    if (rc != 0)
        api_error_from_sim(err, rc, se.message);
    return rc;
}

void api_results_free(sim_result *results, int count)
{
    for (int i = 0; i < count; i++)
        sim_result_free(&results[i]);
}

/* The decoder guarantees 1..API_MAX_MODELS models; callers size results by it. */
static int model_count_ok(const api_request *req)
{
    const int ok = req->model_count >= 1 && req->model_count <= API_MAX_MODELS;
    MS_INVARIANT(ok);
    return ok;
}

int api_run_all(const api_request *req, sim_result *results, api_error *err)
{
    if (!model_count_ok(req)) {
        api_error_set(err, 500, "internal", NULL, "request has %d models", req->model_count);
        return -EINVAL;
    }
    for (int i = 0; i < req->model_count; i++) {
        int rc = api_run_model(req, i, &results[i], err);
        if (rc != 0) {
            api_results_free(results, i);
            return rc;
        }
    }
    return 0;
}

int api_encode(const api_request *req, const sim_result *results, api_format format,
               api_response *out)
{
    /* The writers read results[i].samples rows; the bound counts req's. */
    if (!model_count_ok(req))
        return -EINVAL;
    for (int i = 0; i < req->model_count; i++) {
        const int ok = results[i].data && results[i].samples == req->sim.samples;
        MS_INVARIANT(ok);
        if (!ok)
            return -EINVAL;
    }
    /* the body in one allocation of its worst case (the compare writers add
     * only the divergence arrays, bounded by samples): memory per request is
     * known up front */
    outbuf b;
    const size_t bound = api_response_bound(req);
    outbuf_init(&b, bound);
    if (outbuf_reserve(&b, bound - 1) != 0)
        return -ENOMEM;
    int rc;
    if (format == API_CSV)
        rc = req->kind == API_SIMULATE ? api_write_simulate_csv(&b, req, &results[0])
                                       : api_write_compare_csv(&b, req, results);
    else
        rc = req->kind == API_SIMULATE ? api_write_simulate_json(&b, req, &results[0])
                                       : api_write_compare_json(&b, req, results);
    if (rc != 0) {
        outbuf_free(&b);
        return rc;
    }
    out->status = 200;
    out->content_type = format == API_CSV ? "text/csv; charset=utf-8" : "application/json";
    out->body = outbuf_steal(&b, &out->len);
    return out->body ? 0 : -ENOMEM;
}

int api_encode_error(const api_error *err, api_response *out)
{
    outbuf b;
    outbuf_init(&b, 0);
    api_error_write_json(&b, err);
    out->status = err->status;
    snprintf(out->code, sizeof out->code, "%s", err->code);
    out->content_type = "application/json";
    out->body = outbuf_steal(&b, &out->len);
    return out->body ? 0 : -ENOMEM;
}

int api_handle(api_kind kind, const char *body, size_t len, const api_limits *lim,
               api_format format, api_response *out)
{
    memset(out, 0, sizeof *out);
    api_request req;
    api_error err;
    sim_result results[DYN_MODEL_COUNT];
    memset(results, 0, sizeof results);
    int rc = api_request_decode(body, len, kind, lim, &req, &err);
    if (rc == 0)
        rc = api_run_all(&req, results, &err);
    if (rc == 0) {
        rc = api_encode(&req, results, format, out);
        if (rc != 0)
            api_error_set(&err, 500, "internal", NULL, "out of memory while encoding");
    }
    if (rc != 0)
        rc = api_encode_error(&err, out);
    for (int i = 0; i < DYN_MODEL_COUNT; i++)
        sim_result_free(&results[i]);
    api_request_free(&req);
    return rc;
}

void api_response_free(api_response *r)
{
    if (!r)
        return;
    bulk_free(r->body);
    r->body = NULL;
    r->len = 0;
}
