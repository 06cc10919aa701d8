/*
 * bench_format - nanoseconds per double for the number-formatting
 * candidates of the series writer, on trajectory-like values (the series of
 * a Figure 4 run) and on random doubles.  Prints a table; asserts nothing.
 */
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include <cjson/cJSON.h>

#include "dtoa.h"
#include "outbuf.h"
#include "simulate.h"

static double now(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

typedef int (*fmt_fn)(char *dst, double v);
static int f17(char *d, double v) { return snprintf(d, 32, "%.17g", v); }
static int f9(char *d, double v) { return snprintf(d, 32, "%.9g", v); }
static int fshort(char *d, double v) { return dtoa_shortest_slow(d, v); }
static int fdtoa(char *d, double v) { return dtoa_shortest(d, v); }
static int fcjson(char *d, double v)
{
    cJSON *n = cJSON_CreateNumber(v);
    char *s = cJSON_PrintUnformatted(n);
    int len = (int)strlen(s);
    memcpy(d, s, (size_t)len + 1);
    free(s);
    cJSON_Delete(n);
    return len;
}

static void run(const char *set, const double *v, size_t n)
{
    const struct { const char *name; fmt_fn f; int roundtrips; } c[] = {
        {"cJSON (number node)", fcjson, 0}, {"snprintf %.17g", f17, 1},
        {"snprintf %.9g", f9, 0}, {"shortest by %.15/16/17g search", fshort, 1},
        {"dtoa_shortest (ours, exact)", fdtoa, 1},
    };
    char buf[32];
    for (size_t k = 0; k < sizeof c / sizeof c[0]; k++) {
        size_t bytes = 0, bad = 0;
        double t0 = now();
        for (size_t i = 0; i < n; i++)
            bytes += (size_t)c[k].f(buf, v[i]);
        double dt = now() - t0;
        for (size_t i = 0; i < n; i++) { /* checked outside the timing */
            buf[c[k].f(buf, v[i])] = '\0';
            if (strtod(buf, NULL) != v[i])
                bad++;
        }
        printf("%-10s %-28s %7.1f ns/number %5.1f bytes/number  %s\n", set, c[k].name, 1e9 * dt / (double)n,
               (double)bytes / (double)n, bad ? "does NOT round-trip" : "round-trips");
    }
}

int main(void)
{
    sim_request req;
    sim_request_init(&req);
    const double M[4] = {0.05, 0.25, -0.05, 0.2};
    memcpy(req.torques.constant, M, sizeof M);
    req.t_end = 10;
    req.samples = 50001;
    sim_result r;
    if (sim_run(&req, DYN_EXACT, &r, NULL) != 0)
        return 1;
    size_t n = (size_t)r.series_count * r.samples;
    run("trajectory", r.data, n);
    double *rnd = malloc(n * sizeof *rnd);
    uint64_t x = 88172645463325252ull;
    for (size_t i = 0; i < n; i++) {
        x ^= x << 13, x ^= x >> 7, x ^= x << 17;
        rnd[i] = ldexp((double)(x >> 11) / 9007199254740992.0, (int)(x % 40) - 20) * ((x & 1) ? -1 : 1);
    }
    run("random", rnd, n);
    free(rnd);
    sim_result_free(&r);
    return 0;
}
