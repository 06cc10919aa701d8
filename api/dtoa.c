/* dtoa.c - see dtoa.h for the method. */
#include "dtoa.h"

#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

typedef unsigned __int128 u128;

static const uint64_t pow10_64[20] = {
    1ull, 10ull, 100ull, 1000ull, 10000ull, 100000ull, 1000000ull, 10000000ull,
    100000000ull, 1000000000ull, 10000000000ull, 100000000000ull, 1000000000000ull,
    10000000000000ull, 100000000000000ull, 1000000000000000ull, 10000000000000000ull,
    100000000000000000ull, 1000000000000000000ull, 10000000000000000000ull,
};

static u128 pow10_128(int k)
{
    return k < 20 ? (u128)pow10_64[k] : (u128)pow10_64[19] * pow10_64[k - 19];
}

int dtoa_shortest_slow(char *dst, double v)
{
    char tmp[40];
    int n = 0;
    for (int prec = 15; prec <= 17; prec++) {
        n = snprintf(tmp, sizeof tmp, "%.*g", prec, v);
        if (strtod(tmp, NULL) == v)
            break;
    }
    memcpy(dst, tmp, (size_t)n);
    return n;
}

/* Digits of d (no leading zeros) into buf, returns the count. */
static int digits_of(uint64_t d, char *buf)
{
    char rev[20];
    int n = 0;
    do {
        rev[n++] = (char)('0' + d % 10);
        d /= 10;
    } while (d);
    for (int i = 0; i < n; i++)
        buf[i] = rev[n - 1 - i];
    return n;
}

/* d * 10^x10 as text, JSON style (see header). */
static int place(char *dst, int neg, uint64_t d, int x10)
{
    char dig[20];
    int nd = digits_of(d, dig);
    int X = nd - 1 + x10; /* exponent of the first digit */
    char *p = dst;
    if (neg)
        *p++ = '-';
    /* fixed notation for exponents -4..: unless exponent form is shorter */
    int ax = X < 0 ? -X : X, xd = ax >= 100 ? 3 : ax >= 10 ? 2 : 1;
    int exp_len = nd + (nd > 1) + 1 + (X < 0) + xd;
    int fixed_len = X >= 0 ? (nd > X + 1 ? nd + 1 : X + 1) : 1 + 1 + (-X - 1) + nd;
    int fixed = (X >= -4 && X < 0) || (X >= 0 && fixed_len <= exp_len);
    if (fixed && X >= 0) {
        if (nd <= X + 1) { /* integer: digits then zeros */
            memcpy(p, dig, (size_t)nd);
            p += nd;
            memset(p, '0', (size_t)(X + 1 - nd));
            p += X + 1 - nd;
        } else {
            memcpy(p, dig, (size_t)(X + 1));
            p += X + 1;
            *p++ = '.';
            memcpy(p, dig + X + 1, (size_t)(nd - X - 1));
            p += nd - X - 1;
        }
    } else if (fixed) {
        *p++ = '0';
        *p++ = '.';
        memset(p, '0', (size_t)(-X - 1));
        p += -X - 1;
        memcpy(p, dig, (size_t)nd);
        p += nd;
    } else {
        *p++ = dig[0];
        if (nd > 1) {
            *p++ = '.';
            memcpy(p, dig + 1, (size_t)(nd - 1));
            p += nd - 1;
        }
        p += sprintf(p, "e%d", X);
    }
    return (int)(p - dst);
}

int dtoa_shortest(char *dst, double v)
{
    uint64_t bits;
    memcpy(&bits, &v, sizeof bits);
    const int neg = (int)(bits >> 63);
    const int be = (int)((bits >> 52) & 0x7FF);
    uint64_t m = bits & ((1ull << 52) - 1);
    if (be == 0 || be == 0x7FF) { /* zero, subnormal, non-finite */
        if (m == 0 && be == 0) {
            if (neg)
                *dst++ = '-';
            *dst = '0';
            return 1 + neg;
        }
        return dtoa_shortest_slow(dst, v);
    }
    m |= 1ull << 52;
    const int e = be - 1075; /* v = m 2^e */
    /* floor(log10 v) or one less: never more (v >= 2^(e+52)) */
    const int e10 = (int)floor((e + 52) * 0.30102999566398120);
    const int k = 16 - e10;
    const int pow2 = m == (1ull << 52);
    if (e > 0 || k < 0 || k > 22 || (pow2 && k == 22))
        return dtoa_shortest_slow(dst, v);
    const int s = 1 - e; /* v = (2m) 2^-s */
    const u128 p10 = pow10_128(k);
    const u128 V = (u128)(2 * m) * p10;
    const u128 H = (u128)(2 * m + 1) * p10;
    /* below a power of two the next double down is half an ulp away */
    const u128 L = pow2 ? (u128)(4 * m - 1) * p10 : (u128)(2 * m - 1) * p10;
    const int sl = pow2 ? s + 1 : s;
    uint64_t lo = (uint64_t)(L >> sl) + 1;  /* smallest integer > L / 2^sl */
    uint64_t hi = (uint64_t)((H - 1) >> s); /* largest integer < H / 2^s */
    const uint64_t q = (uint64_t)((V + ((u128)1 << (s - 1))) >> s); /* round(v 10^k) */
    int t = 0;
    for (;;) {
        uint64_t nlo = (lo + 9) / 10, nhi = hi / 10;
        if (nlo > nhi)
            break;
        lo = nlo, hi = nhi, t++;
    }
    uint64_t d = (q + pow10_64[t] / 2) / pow10_64[t]; /* nearest to v at this length */
    if (d < lo)
        d = lo;
    if (d > hi)
        d = hi;
    while (d % 10 == 0) {
        d /= 10;
        t++;
    }
    return place(dst, neg, d, t - k);
}
