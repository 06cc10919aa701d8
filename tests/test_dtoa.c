/*
 * The series writer's number formatter (api/dtoa.c): every output reads back
 * to the same double, and is no longer than the shortest of %.15g/%.16g/%.17g
 * that does.  Millions of random bit patterns (all exponents) and of doubles
 * in the trajectory range, and the edge cases: +-0, subnormals (smallest,
 * largest), DBL_MIN, DBL_MAX, every power of two, integers around 2^53,
 * powers of ten, and neighbours (nextafter) of all of these.
 */
#include <float.h>
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "check.h"
#include "dtoa.h"

static long checked;

static int one(double v)
{
    char a[DTOA_BUFSIZE + 1], b[DTOA_BUFSIZE + 1];
    int na = dtoa_shortest(a, v);
    a[na] = '\0';
    int nb = dtoa_shortest_slow(b, v);
    b[nb] = '\0';
    checked++;
    double back = strtod(a, NULL);
    int ok = memcmp(&back, &v, sizeof v) == 0 && na <= nb && na < DTOA_BUFSIZE;
    if (!ok && check_failed < 20)
        fprintf(stderr, "v=%.17g: '%s' (slow '%s') reads back %.17g\n", v, a, b, back);
    return ok;
}

static void with_neighbours(double v)
{
    CHECK(one(v));
    CHECK(one(nextafter(v, INFINITY)));
    CHECK(one(nextafter(v, -INFINITY)));
    CHECK(one(-v));
}

int main(int argc, char **argv)
{
    long n = argc > 1 ? atol(argv[1]) : 2000000;
    char z[8];
    CHECK(dtoa_shortest(z, 0.0) == 1 && z[0] == '0');
    CHECK(dtoa_shortest(z, -0.0) == 2 && memcmp(z, "-0", 2) == 0);
    char buf[DTOA_BUFSIZE + 1];
    buf[dtoa_shortest(buf, 0.1)] = '\0';
    CHECK(strcmp(buf, "0.1") == 0);
    buf[dtoa_shortest(buf, 123.456)] = '\0';
    CHECK(strcmp(buf, "123.456") == 0);
    buf[dtoa_shortest(buf, 2e-5)] = '\0';
    CHECK(strcmp(buf, "2e-5") == 0);
    buf[dtoa_shortest(buf, 0.001)] = '\0';
    CHECK(strcmp(buf, "0.001") == 0);
    buf[dtoa_shortest(buf, 1e15)] = '\0';
    CHECK(strcmp(buf, "1e15") == 0);
    buf[dtoa_shortest(buf, 5e-324)] = '\0';
    CHECK(strtod(buf, NULL) == 5e-324);

    with_neighbours(DBL_MIN);
    with_neighbours(DBL_MAX / 2);
    CHECK(one(DBL_MAX));
    CHECK(one(4.9406564584124654e-324));
    CHECK(one(2.2250738585072009e-308)); /* largest subnormal */
    for (int e = -1074; e <= 1023; e++)
        with_neighbours(ldexp(1.0, e));
    for (int p = -320; p <= 308; p++)
        with_neighbours(pow(10.0, p));
    for (int64_t i = -1000; i <= 1000; i++) {
        with_neighbours((double)i);
        with_neighbours(9007199254740992.0 + 2.0 * (double)i); /* integers above 2^53 */
        with_neighbours((double)i / 1000.0);
    }
    uint64_t x = 0x853c49e6748fea9bull;
    long fails = 0;
    for (long i = 0; i < n; i++) {
        x ^= x << 13, x ^= x >> 7, x ^= x << 17;
        double v;
        uint64_t bits = x;
        memcpy(&v, &bits, sizeof v);
        if (isfinite(v) && !one(v))
            fails++;
        /* the trajectory range: magnitudes 1e-8 .. 1e6, all mantissas */
        double w = ldexp((double)(x >> 11) / 9007199254740992.0 + 0.5, (int)(x % 67) - 27);
        if (!one((x & 1) ? -w : w))
            fails++;
    }
    CHECK(fails == 0);
    printf("test_dtoa: %ld doubles checked\n", checked);
    return check_summary("test_dtoa");
}
