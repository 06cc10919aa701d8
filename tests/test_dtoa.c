/*
 * test_dtoa.c - api/dtoa.c against an independent oracle, and the encoders
 * (JSON, CSV) that use it.
 *
 * The oracle knows nothing of dtoa.c: it uses only glibc's printf ("%.*e",
 * correctly rounded, ties to even) and strtod (correctly rounded), both
 * exact for every double.  A decimal "reads back" when strtod gives x bit
 * for bit.  For p = 1..17 the p-digit decimals that read back are the ones
 * in x's rounding interval, a run of neighbours around x; the nearest
 * p-digit decimal r is printf's; if r is outside, the only other candidate
 * is r's neighbour one unit in the p-th digit on the other side of x (at a
 * power of two the interval reaches twice as far above x as below, so this
 * happens); nothing further out can be inside if that one is not.  Every
 * p-digit decimal is also a (p+1)-digit one, so "some p-digit decimal reads
 * back" is monotone in p and a binary search over 1..17 finds the shortest
 * p.  The answer is that p's nearest candidate (r if it reads back: printf
 * already broke a tie to the even digit).
 *
 * Then the text dtoa_shortest wrote must be that decimal, in the notation
 * dtoa.h states, a JSON number, within DTOA_MAXLEN and DTOA_BUFSIZE.
 *
 * Sets (counts in the output): hand-checked literals (the examples,
 * values whose shortest form is well known), edges (every power of two and
 * its neighbours, powers of ten, integers, subnormals, extremes), random
 * doubles in every binary exponent, random bit patterns, the trajectory
 * range, and the binade [2^50, 2^51) where half the doubles are exact ties
 * between two shortest candidates.  DTOA_ORACLE_SCALE=k multiplies the
 * random counts by k (the default run takes a few seconds).
 */
#include <errno.h>
#include <float.h>
#include <inttypes.h>
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "check.h"
#include "bulk.h"
#include "dtoa.h"
#include "handler.h"
#include "outbuf.h"
#include "request.h"
#include "response.h"

/* ---- the oracle ------------------------------------------------------------ */

typedef struct decimal {
    uint64_t digits; /* value = digits 10^exp10, digits without trailing zeros */
    int exp10;
} decimal;

static const uint64_t pow10_u64[18] = {
    1ull, 10ull, 100ull, 1000ull, 10000ull, 100000ull, 1000000ull, 10000000ull, 100000000ull,
    1000000000ull, 10000000000ull, 100000000000ull, 1000000000000ull, 10000000000000ull,
    100000000000000ull, 1000000000000000ull, 10000000000000000ull, 100000000000000000ull,
};

static decimal normalized(uint64_t d, int e)
{
    while (d && d % 10 == 0)
        d /= 10, e++;
    return (decimal){d, e};
}

static int same_bits(double a, double b)
{
    return memcmp(&a, &b, sizeof a) == 0;
}

static int reads_back(uint64_t d, int e, double x)
{
    char buf[48];
    snprintf(buf, sizeof buf, "%s%" PRIu64 "e%d", signbit(x) ? "-" : "", d, e);
    return same_bits(strtod(buf, NULL), x);
}

/* printf's p-digit rounding of |x|: D (p digits) 10^E. */
static void nearest_p_digits(double x, int p, uint64_t *D, int *E)
{
    char buf[64];
    snprintf(buf, sizeof buf, "%.*e", p - 1, fabs(x));
    uint64_t d = 0;
    char *s = buf;
    for (; *s != 'e'; s++)
        if (*s != '.')
            d = d * 10 + (uint64_t)(*s - '0');
    *D = d;
    *E = atoi(s + 1) - (p - 1);
}

/* The p-digit decimal next to D 10^E, up (dir = 1) or down, on the p-digit grid. */
static void grid_neighbour(int p, uint64_t D, int E, int dir, uint64_t *nd, int *ne)
{
    *nd = D + (uint64_t)dir, *ne = E;
    if (*nd == pow10_u64[p])
        *nd = pow10_u64[p - 1], *ne = E + 1;
    else if (*nd < pow10_u64[p - 1])
        *nd = pow10_u64[p] - 1, *ne = E - 1;
}

/* The p-digit decimal that reads back and is nearest to x; 0 if none. */
static int candidate(double x, int p, uint64_t *D, int *E)
{
    uint64_t r;
    int re;
    nearest_p_digits(x, p, &r, &re);
    if (reads_back(r, re, x)) {
        *D = r, *E = re;
        return 1;
    }
    /* r is outside the interval on one side of x: try the neighbour on the other */
    char buf[48];
    snprintf(buf, sizeof buf, "%" PRIu64 "e%d", r, re);
    const int r_above = strtod(buf, NULL) > fabs(x);
    uint64_t nd;
    int ne;
    grid_neighbour(p, r, re, r_above ? -1 : 1, &nd, &ne);
    if (!reads_back(nd, ne, x))
        return 0;
    *D = nd, *E = ne;
    return 1;
}

static decimal oracle(double x)
{
    int lo = 1, hi = 17; /* 17 digits always read back */
    uint64_t D = 0;
    int E = 0;
    if (!candidate(x, 16, &D, &E)) /* half of all doubles: one probe */
        lo = 17;
    else
        hi = 16;
    while (lo < hi) {
        const int mid = (lo + hi) / 2;
        if (candidate(x, mid, &D, &E))
            hi = mid;
        else
            lo = mid + 1;
    }
    if (!candidate(x, lo, &D, &E))
        fprintf(stderr, "oracle: no %d-digit decimal reads back to %a\n", lo, x);
    return normalized(D, E);
}

/* ---- what dtoa_shortest wrote ---------------------------------------------- */

static int digit_count(uint64_t d)
{
    int n = 0;
    for (; d; d /= 10)
        n++;
    return n;
}

/* dtoa.h's notation rules, written out plainly (slow): the text it states
 * for neg, d 10^e (d without trailing zeros).  out: 64 bytes. */
static void stated_text(char *out, int neg, decimal dec)
{
    char D[24];
    const int n = snprintf(D, sizeof D, "%" PRIu64, dec.digits);
    const int X = n - 1 + dec.exp10; /* exponent of the first digit */
    char *p = out;
    if (neg)
        *p++ = '-';
    if (dec.digits == 0) {
        strcpy(p, "0");
    } else if (X < DTOA_FIXED_MIN_EXP || X > DTOA_FIXED_MAX_EXP) {
        sprintf(p, "%c%s%se%d", D[0], n > 1 ? "." : "", D + 1, X);
    } else if (X < 0) {
        p += sprintf(p, "0.");
        for (int i = 0; i < -X - 1; i++)
            *p++ = '0';
        strcpy(p, D);
    } else {
        for (int i = 0; i < n || i <= X; i++) { /* digits, zeros up to the point */
            if (i == X + 1)
                *p++ = '.';
            *p++ = i < n ? D[i] : '0';
        }
        *p = '\0';
    }
}

/* RFC 8259: -? (0 | [1-9][0-9]*) (. [0-9]+)? ([eE] [+-]? [0-9]+)? */
static int is_json_number(const char *s, int len)
{
    const char *p = s, *end = s + len;
    p += p < end && *p == '-';
    if (p < end && *p == '0')
        p++;
    else if (p < end && *p >= '1' && *p <= '9')
        while (p < end && *p >= '0' && *p <= '9')
            p++;
    else
        return 0;
    if (p < end && *p == '.') {
        const char *q = ++p;
        while (p < end && *p >= '0' && *p <= '9')
            p++;
        if (p == q)
            return 0;
    }
    if (p < end && (*p == 'e' || *p == 'E')) {
        p++;
        p += p < end && (*p == '+' || *p == '-');
        const char *q = p;
        while (p < end && *p >= '0' && *p <= '9')
            p++;
        if (p == q)
            return 0;
    }
    return p == end;
}

/* The decimal any number text denotes ([-]d[.d][e[+-]d]); 0 if none. */
static int value_of_text(const char *s, int len, decimal *out)
{
    const char *p = s, *end = s + len;
    p += p < end && *p == '-';
    uint64_t d = 0;
    int frac = 0, point = 0, digits = 0;
    for (; p < end && (*p == '.' || (*p >= '0' && *p <= '9')); p++) {
        if (*p == '.') {
            point = 1;
            continue;
        }
        if (d >= 1000000000000000000ull)
            return 0; /* more than 19 significant digits */
        d = d * 10 + (uint64_t)(*p - '0');
        frac += point, digits++;
    }
    long exp = 0;
    if (p < end && (*p == 'e' || *p == 'E')) {
        p++;
        const int neg = p < end && *p == '-';
        p += p < end && (*p == '-' || *p == '+');
        for (; p < end && *p >= '0' && *p <= '9' && exp < 100000; p++)
            exp = exp * 10 + (*p - '0');
        exp = neg ? -exp : exp;
    }
    if (p != end || !digits)
        return 0;
    *out = normalized(d, (int)exp - frac);
    return 1;
}

typedef struct tally {
    const char *name;
    long checked, wrong, not_read_back, not_shortest, not_nearest, bad_text;
} tally;

static int shown;

static void check_one(tally *t, double x)
{
    char buf[DTOA_BUFSIZE + 16];
    memset(buf, 0x5A, sizeof buf);
    const int n = dtoa_shortest(buf, x);
    int scribbled = n <= 0 || n > DTOA_BUFSIZE;
    for (size_t i = DTOA_BUFSIZE; i < sizeof buf; i++)
        scribbled |= buf[i] != 0x5A;
    t->checked++;
    const decimal want = x == 0 ? (decimal){0, 0} : oracle(x);
    decimal got = {0, 0};
    const int parsed = !scribbled && value_of_text(buf, n, &got);
    if (parsed && got.digits == want.digits && got.exp10 == want.exp10) {
        char want_text[64];
        stated_text(want_text, signbit(x) != 0, want);
        if (n <= DTOA_MAXLEN && is_json_number(buf, n) && (size_t)n == strlen(want_text) &&
            memcmp(buf, want_text, (size_t)n) == 0)
            return;
        t->bad_text++;
    } else if (!parsed || (x != 0 && !reads_back(got.digits, got.exp10, x))) {
        t->not_read_back++;
    } else if (digit_count(got.digits) > digit_count(want.digits)) {
        t->not_shortest++;
    } else {
        t->not_nearest++;
    }
    t->wrong++;
    if (shown++ < 12)
        fprintf(stderr, "%s: %a (%.17g): wrote '%.*s', oracle %" PRIu64 "e%d\n", t->name, x, x,
                scribbled ? 0 : n, buf, want.digits, want.exp10);
}

static void check_pm(tally *t, double x)
{
    check_one(t, x);
    check_one(t, -x);
}

static void report(const tally *t)
{
    printf("test_dtoa: %-27s %8ld checked, %6ld wrong: %ld do not read back, %ld not shortest, "
           "%ld not nearest, %ld not in the stated notation\n",
           t->name, t->checked, t->wrong, t->not_read_back, t->not_shortest, t->not_nearest, t->bad_text);
    CHECK(t->wrong == 0);
}

static uint64_t rng = 0x853c49e6748fea9bull;
static uint64_t next_random(void) /* xorshift64 */
{
    rng ^= rng << 13, rng ^= rng >> 7, rng ^= rng << 17;
    return rng;
}

static double from_bits(uint64_t b)
{
    double v;
    memcpy(&v, &b, sizeof v);
    return v;
}

static uint64_t to_bits(double v)
{
    uint64_t b;
    memcpy(&b, &v, sizeof b);
    return b;
}

/* ---- the sets ---------------------------------------------------------------- */

/* Shortest forms known independently of this code: the two examples
 * and what ECMAScript and Python print for these values. */
static void literals(void)
{
    static const struct { double v; const char *text; } cases[] = {
        {0.0, "0"},
        {-0.0, "-0"},
        {0.00010163652632523201, "0.00010163652632523201"}, /* issue 13: not ...202 */
        {4.9406564584124654e-324, "5e-324"},                 /* issue 13: smallest subnormal */
        {9.8813129168249309e-324, "1e-323"},
        {1.4821969375237396e-323, "1.5e-323"},
        {2.2250738585072009e-308, "2.225073858507201e-308"}, /* largest subnormal */
        {2.2250738585072014e-308, "2.2250738585072014e-308"},
        {1.7976931348623157e308, "1.7976931348623157e308"},
        {-1.7976931348623157e308, "-1.7976931348623157e308"},
        {0.1, "0.1"},
        {0.1 + 0.2, "0.30000000000000004"},
        {1.0 / 3.0, "0.3333333333333333"},
        {2.0 / 3.0, "0.6666666666666666"},
        {123.456, "123.456"},
        {1.5, "1.5"},
        {100, "100"},
        {1000, "1000"},
        {0.0001, "0.0001"},
        {0.00012, "0.00012"},
        {0.00001, "1e-5"},
        {2e-5, "2e-5"},
        {1e-7, "1e-7"},
        {1e15, "1000000000000000"},
        {9007199254740992.0, "9007199254740992"},
        {9007199254740994.0, "9007199254740994"},
        {1e16, "1e16"},
        {1e21, "1e21"},
        {1e22, "1e22"},
        {1e23, "1e23"},
        {123456789012345680000.0, "1.2345678901234568e20"},
        {5e-324 * 3, "1.5e-323"},
        {1125899906842624.25, "1125899906842624.2"}, /* 2^50 + 1/4: a tie, to even */
        {1125899906842624.75, "1125899906842624.8"}, /* 2^50 + 3/4: a tie, to even */
        {-2.5e-300, "-2.5e-300"},
        {0.3, "0.3"},
        {299792458, "299792458"},
        {6.02214076e23, "6.02214076e23"},
    };
    char buf[DTOA_BUFSIZE + 1];
    for (size_t i = 0; i < sizeof cases / sizeof cases[0]; i++) {
        buf[dtoa_shortest(buf, cases[i].v)] = '\0';
        if (strcmp(buf, cases[i].text) != 0)
            fprintf(stderr, "literal: %a wrote '%s', want '%s'\n", cases[i].v, buf, cases[i].text);
        CHECK(strcmp(buf, cases[i].text) == 0);
    }
}

static void edges(tally *t)
{
    for (int e = -1074; e <= 1023; e++) { /* powers of two: the lower gap is half */
        const double p = ldexp(1.0, e);
        uint64_t b = to_bits(p);
        for (int d = -3; d <= 3; d++)
            if (b + (uint64_t)d < 0x7FF0000000000000ull && (d >= 0 || b >= (uint64_t)-d))
                check_pm(t, from_bits(b + (uint64_t)d));
    }
    for (int e = -325; e <= 309; e++) { /* powers of ten and their neighbours */
        char s[16];
        snprintf(s, sizeof s, "1e%d", e);
        const double p = strtod(s, NULL);
        if (p == 0 || isinf(p))
            continue;
        check_pm(t, p);
        check_pm(t, nextafter(p, 0));
        check_pm(t, nextafter(p, INFINITY));
    }
    for (int64_t i = 1; i <= 20000; i++) /* integers */
        check_pm(t, (double)i);
    for (int64_t i = -2000; i <= 2000; i++) {
        check_pm(t, 9007199254740992.0 + 2.0 * (double)i); /* around 2^53 */
        check_pm(t, 1e15 + (double)i);
        check_pm(t, 1e16 + 2.0 * (double)i);
        check_pm(t, (double)i / 1000.0);
    }
    for (uint64_t c = 1; c <= 20000; c++) /* the smallest subnormals */
        check_one(t, from_bits(c));
    for (uint64_t c = 0; c < 1000; c++) { /* largest subnormals, largest doubles */
        check_one(t, from_bits(0x000FFFFFFFFFFFFFull - c));
        check_one(t, from_bits(0x7FEFFFFFFFFFFFFFull - c));
    }
}

static void every_exponent(tally *t, long per_exponent)
{
    for (uint64_t biased = 0; biased < 0x7FF; biased++)
        for (long i = 0; i < per_exponent; i++)
            check_one(t, from_bits(biased << 52 | (next_random() & 0x800FFFFFFFFFFFFFull)));
}

static void random_bits(tally *t, long n)
{
    for (long i = 0; i < n;) {
        const double v = from_bits(next_random());
        if (isfinite(v))
            check_one(t, v), i++;
    }
}

static void trajectory_range(tally *t, long n) /* magnitudes 1e-8 .. 1e6 */
{
    for (long i = 0; i < n; i++) {
        const uint64_t x = next_random();
        const double w = ldexp((double)(x >> 11) / 9007199254740992.0 + 0.5, (int)(x % 67) - 27);
        check_one(t, (x & 1) ? -w : w);
    }
}

static void tie_binade(tally *t, long n) /* [2^50, 2^51): x.25 and x.75 are ties */
{
    for (long i = 0; i < n; i++)
        check_one(t, from_bits(0x4310000000000000ull | (next_random() & 0x000FFFFFFFFFFFFFull)));
}

/* ---- the encoders: same formatter, and the one reservation holds -------- */

static int decode(const char *json, api_kind kind, api_request *req)
{
    api_limits lim;
    api_limits_default(&lim);
    api_error err;
    return api_request_decode(json, strlen(json), kind, &lim, req, &err);
}

/* A result with the series a run of m on *req has (NULL: torque-driven). */
static void fill_result(sim_result *r, const sim_request *req, dyn_model m, size_t samples,
                        double value)
{
    sim_request torque_driven;
    sim_request_init(&torque_driven);
    memset(r, 0, sizeof *r);
    r->model = m;
    r->robot = robot_params_default();
    r->samples = samples;
    r->series_count = sim_series_layout(req ? req : &torque_driven, m, r->series);
    r->data = bulk_alloc((size_t)r->series_count * samples * sizeof(double)); /* sim_result_free releases it */
    for (size_t i = 0; i < (size_t)r->series_count * samples; i++)
        r->data[i] = value;
}

/* With every number at the longest text there is, each request kind and
 * format still fits in the bound reserved once (the buffer never grows). */
static void worst_case_fits(void)
{
    const double LONGEST = -2.2250738585072014e-308;
#define TORQUES "\"torques\":{\"type\":\"constant\",\"values\":[0,0,0,0]},"
    static const char *bodies[] = {
        "{" TORQUES "\"models\":[\"exact\",\"approximate\",\"approximate_nonholonomic\"],\"t_end\":1,\"samples\":2000}",
        "{" TORQUES "\"models\":[\"approximate_nonholonomic\",\"exact\",\"approximate\"],\"t_end\":1,\"samples\":2000}",
        "{" TORQUES "\"models\":[\"approximate\",\"approximate_nonholonomic\"],\"t_end\":1,\"samples\":2}",
    };
#undef TORQUES
    for (size_t i = 0; i < sizeof bodies / sizeof bodies[0]; i++) {
        api_request req;
        CHECK(decode(bodies[i], API_COMPARE, &req) == 0);
        sim_result runs[3];
        /* 24-character numbers everywhere; the same t (divergence needs it),
         * other x, y, psi: the divergence arrays are 23 and 24 characters */
        for (int m = 0; m < req.model_count; m++) {
            fill_result(&runs[m], &req.sim, req.models[m], req.sim.samples, m ? -1.0000000000000002e-300 : LONGEST);
            for (size_t j = 0; j < req.sim.samples; j++)
                runs[m].data[j] = LONGEST;
        }
        for (int f = 0; f < 2; f++) {
            api_response out;
            memset(&out, 0, sizeof out);
            const int rc = api_encode(&req, runs, f ? API_CSV : API_JSON, &out);
            CHECK(rc == 0);
            CHECK(rc == 0 && out.len < api_response_bound(&req));
            bulk_free(out.body);
        }
        for (int m = 0; m < req.model_count; m++)
            sim_result_free(&runs[m]);
        api_request_free(&req);
    }
}

/* The CSV and JSON writers print each number as dtoa_shortest does; NaN is
 * null in JSON and an empty cell in CSV. */
static void writers_use_the_formatter(void)
{
    static const double v[] = {0.00010163652632523201, 5e-324, -0.0, 1e16, 0.1, NAN};
    static const char *text[] = {"0.00010163652632523201", "5e-324", "-0", "1e16", "0.1", ""};
    enum { N = sizeof v / sizeof v[0] };
    outbuf b;
    outbuf_init(&b, 0);
    outbuf_putc(&b, '[');
    outbuf_doubles(&b, v, N, ',', 0);
    outbuf_putc(&b, ']');
    char *s = outbuf_steal(&b, NULL);
    CHECK(s && strcmp(s, "[0.00010163652632523201,5e-324,-0,1e16,0.1,null]") == 0);
    bulk_free(s);

    /* CSV: row j holds v[j] in every one of the approximate model's columns */
    sim_result r;
    fill_result(&r, NULL, DYN_APPROXIMATE, N, 0);
    for (int k = 0; k < SIM_SERIES_COMMON; k++)
        memcpy(r.data + (size_t)k * N, v, sizeof v);
    outbuf_init(&b, 0);
    const api_request everything = {.kind = API_SIMULATE}; /* zero output: every series, shortest */
    CHECK(api_write_simulate_csv(&b, &everything, &r) == 0);
    s = outbuf_steal(&b, NULL);
    char want[4096] = "";
    for (int j = 0; j < N; j++)
        for (int k = 0; k < SIM_SERIES_COMMON; k++) {
            strcat(want, text[j]);
            strcat(want, k + 1 < SIM_SERIES_COMMON ? "," : "\n");
        }
    const char *body = s ? strchr(s, '\n') : NULL; /* after the header row */
    CHECK(body && strcmp(body + 1, want) == 0);
    bulk_free(s);
    sim_result_free(&r);
}

int main(void)
{
    const char *env = getenv("DTOA_ORACLE_SCALE");
    const long scale = env && atol(env) > 0 ? atol(env) : 1;
    literals();
    tally sets[] = {{.name = "edges"}, {.name = "every binary exponent"}, {.name = "random bit patterns"},
                    {.name = "trajectory range 1e-8..1e6"}, {.name = "ties: [2^50, 2^51)"}};
    edges(&sets[0]);
    every_exponent(&sets[1], 100 * scale);
    random_bits(&sets[2], 300000 * scale);
    trajectory_range(&sets[3], 300000 * scale);
    tie_binade(&sets[4], 50000 * scale);
    long total = 0, wrong = 0;
    for (size_t i = 0; i < sizeof sets / sizeof sets[0]; i++) {
        report(&sets[i]);
        total += sets[i].checked, wrong += sets[i].wrong;
    }
    printf("test_dtoa: %ld doubles against the oracle, %ld wrong (%.3f %%)\n", total, wrong,
           100.0 * (double)wrong / (double)total);
    writers_use_the_formatter();
    worst_case_fits();
    return check_summary("test_dtoa");
}
