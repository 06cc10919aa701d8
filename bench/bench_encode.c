/*
 * bench_encode - the whole response encoder as the server runs it
 * (api_encode: one exact reservation of api_response_bound, then
 * api/response.c writing the series with api/dtoa.c), JSON and CSV, against
 * cJSON (build the tree, then cJSON_PrintUnformatted), on the Figure 4 exact
 * run at 501, 5001 and 50001 samples; and the share of encoding in a whole
 * simulate (solve + encode).  MB/s = output bytes / wall time on one core,
 * best of several passes.  Prints; asserts nothing.
 */
#include <cjson/cJSON.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "handler.h"
#include "response.h"
#include "simulate.h"

static double now(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static char *cjson_encode(const sim_result *r, size_t *len)
{
    cJSON *root = cJSON_CreateObject(), *series = cJSON_AddObjectToObject(root, "series");
    for (int k = 0; k < r->series_count; k++)
        cJSON_AddItemToObject(series, sim_series_name(r->series[k]),
                              cJSON_CreateDoubleArray(r->data + (size_t)k * r->samples, (int)r->samples));
    char *out = cJSON_PrintUnformatted(root);
    *len = out ? strlen(out) : 0;
    cJSON_Delete(root);
    return out;
}

/* Best time of `reps` api_encode calls; *len gets the body's length. */
static double time_encode(const api_request *req, const sim_result *r, api_format f, int reps, size_t *len)
{
    double best = 1e30;
    for (int k = 0; k < reps; k++) {
        api_response out;
        memset(&out, 0, sizeof out);
        const double t0 = now();
        if (api_encode(req, r, f, &out) != 0)
            return NAN;
        best = fmin(best, now() - t0);
        *len = out.len;
        api_response_free(&out);
    }
    return best;
}

static void row(size_t samples, const char *writer, size_t bytes, size_t numbers, double s)
{
    printf("%8zu %-36s %10zu %9.3f %8.1f %9.1f\n", samples, writer, bytes, s * 1e3, (double)bytes / s / 1e6,
           1e9 * s / (double)numbers);
}

int main(void)
{
    api_request areq;
    memset(&areq, 0, sizeof areq);
    areq.kind = API_SIMULATE;
    areq.model_count = 1;
    areq.models[0] = DYN_EXACT;
    printf("%8s %-36s %10s %9s %8s %9s\n", "samples", "writer", "bytes", "ms", "MB/s", "ns/number");
    for (size_t samples = 501; samples <= 50001; samples = samples * 10 - 9) {
        sim_request req;
        sim_request_init(&req);
        const double M[4] = {0.05, 0.25, -0.05, 0.2};
        memcpy(req.torques.constant, M, sizeof M);
        req.t_end = 10;
        req.samples = samples;
        sim_result r;
        const double ts = now();
        if (sim_run(&req, DYN_EXACT, &r, NULL) != 0)
            return 1;
        const double solve = now() - ts;
        areq.sim = req;
        const size_t numbers = (size_t)r.series_count * samples;
        const int reps = samples < 10000 ? 50 : 7;
        size_t len = 0;
        const double json = time_encode(&areq, &r, API_JSON, reps, &len);
        row(samples, "api_encode JSON (ours)", len, numbers, json);
        const double csv = time_encode(&areq, &r, API_CSV, reps, &len);
        row(samples, "api_encode CSV (ours)", len, numbers, csv);
        double cbest = 1e30;
        size_t clen = 0;
        for (int k = 0; k < (samples < 10000 ? 5 : 2); k++) {
            const double t0 = now();
            free(cjson_encode(&r, &clen));
            cbest = fmin(cbest, now() - t0);
        }
        row(samples, "cJSON tree + PrintUnformatted", clen, numbers, cbest);
        printf("# %zu samples: solve %.3f ms, JSON encode %.3f ms: encoding is %.0f%% of solve + encode\n",
               samples, solve * 1e3, json * 1e3, 100 * json / (json + solve));
        sim_result_free(&r);
        sim_request_free(&req);
    }
    return 0;
}
