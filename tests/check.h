/*
 * check.h - the few assertion macros the C tests share.  Each failed check
 * prints file:line and the values; check_summary() prints
 * "N passed, N failed" and gives the exit status for ctest.
 */
#ifndef MECANUM_CHECK_H
#define MECANUM_CHECK_H

#include <math.h>
#include <stdio.h>

static int check_passed, check_failed;

#define CHECK(cond)                                                                          \
    do {                                                                                     \
        if (cond) {                                                                          \
            check_passed++;                                                                  \
        } else {                                                                             \
            check_failed++;                                                                  \
            fprintf(stderr, "%s:%d: CHECK(%s) failed\n", __FILE__, __LINE__, #cond);         \
        }                                                                                    \
    } while (0)

/* |a - b| <= tol, reported with both values. */
#define CHECK_NEAR(a, b, tol)                                                                \
    do {                                                                                     \
        double a_ = (a), b_ = (b), t_ = (tol);                                               \
        if (fabs(a_ - b_) <= t_) {                                                           \
            check_passed++;                                                                  \
        } else {                                                                             \
            check_failed++;                                                                  \
            fprintf(stderr, "%s:%d: %s = %.17g, %s = %.17g, |diff| = %.3g > %.3g\n",         \
                    __FILE__, __LINE__, #a, a_, #b, b_, fabs(a_ - b_), t_);                  \
        }                                                                                    \
    } while (0)

static inline int check_summary(const char *name)
{
    printf("%s: %d passed, %d failed\n", name, check_passed, check_failed);
    return check_failed ? 1 : 0;
}

/* A small deterministic generator so failures reproduce (xorshift64*). */
static unsigned long long check_rng_state = 0x9E3779B97F4A7C15ull;
static inline double check_uniform(double lo, double hi)
{
    unsigned long long x = check_rng_state;
    x ^= x >> 12, x ^= x << 25, x ^= x >> 27;
    check_rng_state = x;
    double u = (double)((x * 2685821657736338717ull) >> 11) / 9007199254740992.0;
    return lo + (hi - lo) * u;
}

#endif
