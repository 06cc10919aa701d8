/*
 * bench_encode - throughput of the series writer (api/response.c with
 * api/dtoa.c) against cJSON (build the tree, then cJSON_PrintUnformatted),
 * on the Figure 4 exact run at 501, 5001 and 50001 samples; and the share
 * of encoding in a whole 5001-sample simulate (solve + encode).
 * MB/s = output bytes / wall time, one core.  Prints; asserts nothing.
 */
#include <cjson/cJSON.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "outbuf.h"
#include "response.h"
#include "simulate.h"

static double now(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static char *cjson_encode(const sim_result *r, size_t *len, double *print_only)
{
    cJSON *root = cJSON_CreateObject(), *series = cJSON_AddObjectToObject(root, "series");
    for (int s = 0; s < r->series_count; s++)
        cJSON_AddItemToObject(series, sim_series_name((sim_series)s),
                              cJSON_CreateDoubleArray(sim_result_series(r, (sim_series)s), (int)r->samples));
    double t0 = now();
    char *out = cJSON_PrintUnformatted(root);
    *print_only = now() - t0;
    *len = strlen(out);
    cJSON_Delete(root);
    return out;
}

int main(void)
{
    api_request areq;
    memset(&areq, 0, sizeof areq);
    areq.kind = API_SIMULATE;
    areq.model_count = 1;
    printf("%8s %-34s %10s %10s %9s\n", "samples", "writer", "bytes", "ms", "MB/s");
    for (size_t samples = 501; samples <= 50001; samples = samples * 10 - 9) {
        sim_request req;
        sim_request_init(&req);
        const double M[4] = {0.05, 0.25, -0.05, 0.2};
        memcpy(req.torques.constant, M, sizeof M);
        req.t_end = 10;
        req.samples = samples;
        areq.sim = req;
        sim_result r;
        double ts = now();
        if (sim_run(&req, DYN_EXACT, &r, NULL) != 0)
            return 1;
        double solve = now() - ts;
        int reps = samples < 10000 ? 50 : 5;
        double best = 1e30;
        size_t len = 0;
        for (int k = 0; k < reps; k++) {
            outbuf b;
            outbuf_init(&b, 0);
            double t0 = now();
            api_write_simulate_json(&b, &areq, &r);
            best = fmin(best, now() - t0);
            len = b.len;
            outbuf_free(&b);
        }
        printf("%8zu %-34s %10zu %10.3f %9.1f\n", samples, "series writer (ours)", len, best * 1e3, len / best / 1e6);
        double cbest = 1e30, pbest = 1e30;
        size_t clen = 0;
        for (int k = 0; k < (reps > 10 ? 10 : reps); k++) {
            double po, t0 = now();
            char *s = cjson_encode(&r, &clen, &po);
            cbest = fmin(cbest, now() - t0);
            pbest = fmin(pbest, po);
            free(s);
        }
        printf("%8zu %-34s %10zu %10.3f %9.1f\n", samples, "cJSON tree + PrintUnformatted", clen, cbest * 1e3,
               clen / cbest / 1e6);
        printf("%8zu %-34s %10zu %10.3f %9.1f\n", samples, "cJSON_PrintUnformatted alone", clen, pbest * 1e3,
               clen / pbest / 1e6);
        if (samples == 5001)
            printf("# 5001 samples: solve %.3f ms, encode %.3f ms: encoding is %.0f%% of solve + encode\n",
                   solve * 1e3, best * 1e3, 100 * best / (best + solve));
        sim_result_free(&r);
        sim_request_free(&req);
    }
    return 0;
}
