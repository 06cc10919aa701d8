/*
 * bench_gzip - what gzip costs and saves on the API's replies
 * (server/http/response_gzip.h): the Figure 4 exact run (torques (102), t_end
 * 10 s) at 1001 and 50001 samples, JSON and CSV as api_encode writes them,
 * compressed by gzip_compress (server/base/compress.c) at levels 1, 6 and 9.
 * Per row: the body's size, the compressed size and ratio, the CPU time of
 * compressing (this thread's CPU clock, best of several passes, so other
 * processes on the machine slow it less than wall time) next to the CPU
 * time of encoding the same body, and the peak memory the server reserves
 * for it (gzip_peak_bytes).  Prints; asserts nothing.
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "base/compress.h"
#include "bulk.h"
#include "handler.h"
#include "simulate.h"

static double cpu_now(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

/* Best CPU time of `reps` encodes; *out keeps the last body. */
static double time_encode(const api_request *req, const sim_result *r, api_format f, int reps, api_response *out)
{
    double best = 1e30;
    for (int k = 0; k < reps; k++) {
        api_response_free(out);
        memset(out, 0, sizeof *out);
        const double t0 = cpu_now();
        if (api_encode(req, r, f, out) != 0)
            return NAN;
        best = fmin(best, cpu_now() - t0);
    }
    return best;
}

static void gzip_rows(size_t samples, const char *format, const api_response *body, double encode_s, int reps)
{
    static const int levels[] = {1, 6, 9};
    for (size_t i = 0; i < sizeof levels / sizeof levels[0]; i++) {
        double best = 1e30;
        size_t zlen = 0;
        for (int k = 0; k < reps; k++) {
            char *z = NULL;
            const double t0 = cpu_now();
            if (gzip_compress(body->body, body->len, levels[i], &z, &zlen) != 0)
                return;
            best = fmin(best, cpu_now() - t0);
            bulk_free(z);
        }
        printf("%8zu %-5s %5d %11zu %11zu %7.2f %10.2f %9.1f %10.2f %8.2f %12zu\n", samples, format, levels[i],
               body->len, zlen, (double)body->len / (double)zlen, best * 1e3, (double)body->len / best / 1e6,
               encode_s * 1e3, best / encode_s, gzip_peak_bytes(body->len));
    }
}

int main(void)
{
    api_request areq;
    memset(&areq, 0, sizeof areq);
    areq.kind = API_SIMULATE;
    areq.model_count = 1;
    areq.models[0] = DYN_EXACT;
    printf("%8s %-5s %5s %11s %11s %7s %10s %9s %10s %8s %12s\n", "samples", "body", "level", "bytes", "gzip bytes",
           "ratio", "gzip ms", "MB/s in", "encode ms", "gz/enc", "peak held");
    const size_t cases[] = {1001, 50001};
    for (size_t c = 0; c < sizeof cases / sizeof cases[0]; c++) {
        sim_request req;
        sim_request_init(&req);
        const double M[4] = {0.05, 0.25, -0.05, 0.2};
        memcpy(req.torques.constant, M, sizeof M);
        req.t_end = 10;
        req.samples = cases[c];
        sim_result r;
        if (sim_run(&req, DYN_EXACT, &r, NULL) != 0)
            return 1;
        areq.sim = req;
        const int reps = cases[c] < 10000 ? 30 : 5;
        for (int f = 0; f < 2; f++) {
            api_response body;
            memset(&body, 0, sizeof body);
            const double enc = time_encode(&areq, &r, f ? API_CSV : API_JSON, reps, &body);
            gzip_rows(cases[c], f ? "CSV" : "JSON", &body, enc, reps);
            api_response_free(&body);
        }
        sim_result_free(&r);
        sim_request_free(&req);
    }
    return 0;
}
