/*
 * dtoa.c - see dtoa.h for what is written.
 *
 * Algorithm: Schubfach, R. Giulietti, "The Schubfach way to render doubles"
 * (2020; the algorithm behind Java's Double.toString since JDK 19).  Written here from the paper; the names (c, q, k, g, h, vb, vbl,
 * vbr, s, t, u', w') are the paper's.
 *
 * For finite v = c 2^q > 0, the decimals that read back to v are those in
 * the rounding interval R = [vl, vr], closed when c is even (round-half-
 * even reads the bounds back to v), open when odd; vl = (c - 1/2) 2^q,
 * vr = (c + 1/2) 2^q, except vl = (c - 1/4) 2^q at a power of two above the
 * smallest normal ("irregular spacing": the next double down is half as far).
 * Let k = floor(log10 |R|), so 10^k <= |R| < 10^(k+1).  Then R holds at most
 * one multiple of 10^(k+1) and at least one of 10^k, and:
 *  - if R holds a multiple of 10^(k+1) (u' = s' 10^k or w' = s' 10^k +
 *    10^(k+1), where s = floor(v / 10^k), s' = 10 floor(s / 10)), it is
 *    the only decimal in R with that few digits: the answer;
 *  - otherwise the answer is whichever of u = s 10^k and w = (s + 1) 10^k
 *    lies in R, the nearer one to v if both do (ties: even s).
 * The comparisons need 4 v / 10^k, 4 vl / 10^k, 4 vr / 10^k only through
 * their round-to-odd values (floor, with the last bit set when inexact):
 * those order exactly against the multiples of 4 compared with.  They are
 * computed from one 126-bit approximation g of 10^-k; the paper shows
 * that with the lowest 64 bits of the 190-bit product ignored, every
 * comparison comes out as with the exact values, for every double.  Integers below
 * 2^53 take the paper's shortcut: no other integer is in R.
 *
 * The table of g is computed once at start-up (before main, by a
 * constructor) in exact multi-word integer arithmetic, so no number here is
 * copied from elsewhere; after that the conversion only reads it, from any
 * thread.  Tested against an independent oracle in tests/test_dtoa.c.
 */
#include "dtoa.h"

#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>

#include "../model/invariant.h"

typedef unsigned __int128 u128;

enum {
    Q_MIN = -1074, /* exponent q of subnormals and the smallest binade */
    Q_MAX = 971,
    K_MIN = -324, /* floor(log10 |R|) over all doubles */
    K_MAX = 292
};
#define C_MIN_NORMAL (1ull << 52) /* the hidden bit */

/* g = hi 2^64 + lo = floor(10^-k 2^-r) + 1 with 2^125 <= 10^-k 2^-r < 2^126,
 * and flog2 = floor(log2 10^-k) = r + 125. */
typedef struct pow10_approx {
    uint64_t hi, lo;
    int flog2;
} pow10_approx;

static pow10_approx g_table[K_MAX - K_MIN + 1];

/* ---- start-up: the table, in exact arithmetic ---------------------------- */

enum { LIMBS = 18 }; /* 1152 bits: holds 10^325 and 2^1100 */
typedef struct big {
    uint64_t w[LIMBS]; /* little-endian */
} big;

static void big_mul10(big *b)
{
    uint64_t carry = 0;
    for (int i = 0; i < LIMBS; i++) {
        u128 p = (u128)b->w[i] * 10 + carry;
        b->w[i] = (uint64_t)p;
        carry = (uint64_t)(p >> 64);
    }
    MS_INVARIANT(carry == 0);
}

static void big_div10(big *b) /* floor(b / 10) */
{
    u128 rem = 0;
    for (int i = LIMBS - 1; i >= 0; i--) {
        u128 cur = rem << 64 | b->w[i];
        b->w[i] = (uint64_t)(cur / 10);
        rem = cur % 10;
    }
}

static int big_bitlen(const big *b)
{
    for (int i = LIMBS - 1; i >= 0; i--)
        if (b->w[i])
            return 64 * i + 64 - __builtin_clzll(b->w[i]);
    return 0;
}

/* The top 126 bits of b (len = its bit length): floor(b 2^(126 - len)). */
static u128 big_top126(const big *b, int len)
{
    if (len <= 126)
        return ((u128)b->w[1] << 64 | b->w[0]) << (126 - len);
    const int shift = len - 126, i = shift / 64, off = shift % 64;
    uint64_t w[3];
    for (int j = 0; j < 3; j++)
        w[j] = i + j < LIMBS ? b->w[i + j] : 0;
    const uint64_t lo = off ? w[0] >> off | w[1] << (64 - off) : w[0];
    const uint64_t hi = off ? w[1] >> off | w[2] << (64 - off) : w[1];
    return (u128)hi << 64 | lo; /* 126 bits: bits shift .. len-1 of b */
}

static void set_g(int k, u128 beta_floor, int flog2)
{
    MS_INVARIANT(beta_floor >> 125 == 1);
    u128 g = beta_floor + 1;
    g_table[k - K_MIN] = (pow10_approx){(uint64_t)(g >> 64), (uint64_t)g, flog2};
}

/* floor(q log10 2) and floor(log10(3/4 2^q)) = floor(q log10 2 - log10 4/3)
 * for Q_MIN <= q <= Q_MAX, in fixed point with 32 fractional bits:
 * 1292913986 = round(2^32 log10 2), 536607788 = round(2^32 log10 4/3).
 * Their error (< 2e-7) is far below the distance of these logarithms from
 * an integer (checked for every q at start-up). */
static int floor_shift32(int64_t x)
{
    return (int)((x + ((int64_t)1 << 52)) >> 32) - (1 << 20); /* floor, x < 0 too */
}

static int flog10_pow2(int q)
{
    return floor_shift32((int64_t)q * 1292913986);
}

static int flog10_three_quarters_pow2(int q)
{
    return floor_shift32((int64_t)q * 1292913986 - 536607788);
}

static void check_exponent_formulas(void) /* after the table is built */
{
    for (int q = Q_MIN; q <= Q_MAX; q++) {
        const double x = q * log10(2.0), y = x + log10(0.75);
        MS_INVARIANT(q == 0 || fabs(x - nearbyint(x)) > 1e-6);
        MS_INVARIANT(fabs(y - nearbyint(y)) > 1e-6);
        MS_INVARIANT(flog10_pow2(q) == (int)floor(x));
        MS_INVARIANT(flog10_three_quarters_pow2(q) == (int)floor(y));
        /* the shift h of shortest_decimal keeps cbr << h below 2^64 */
        for (int irregular = 0; irregular < 2; irregular++) {
            const int k = irregular ? flog10_three_quarters_pow2(q) : flog10_pow2(q);
            const int h = q + g_table[k - K_MIN].flog2 + 2;
            MS_INVARIANT(k >= K_MIN && k <= K_MAX && h >= 1 && h <= 9);
        }
    }
}

__attribute__((constructor)) static void build_g_table(void)
{
    big p = {{1}}; /* 10^m, m = -k = 0, 1, ..., -K_MIN */
    for (int m = 0; m <= -K_MIN; m++) {
        const int len = big_bitlen(&p);
        set_g(-m, big_top126(&p, len), len - 1);
        big_mul10(&p);
    }
    big q = {{0}}; /* floor(2^1100 / 10^k), k = 1 .. K_MAX */
    q.w[1100 / 64] = 1ull << (1100 % 64);
    for (int k = 1; k <= K_MAX; k++) {
        big_div10(&q);
        const int len = big_bitlen(&q);
        MS_INVARIANT(len >= 126);
        /* its top 126 bits are floor(2^N / 10^k), N = 1100 - (len - 126), so
         * 10^-k 2^N lies in [2^125, 2^126): floor(log2 10^-k) = 125 - N */
        set_g(k, big_top126(&q, len), len - 1101);
    }
    check_exponent_formulas();
}

/* ---- the conversion ------------------------------------------------------ */

/* The paper's r_o': g cp 2^-127 rounded to odd, ignoring the
 * lowest 64 bits of the product (they hold only g's own rounding error). */
static inline uint64_t round_to_odd(const pow10_approx *g, uint64_t cp)
{
    const u128 lo = (u128)g->lo * cp, hi = (u128)g->hi * cp;
    const u128 z = hi + (lo >> 64);                   /* floor(g cp / 2^64) */
    const uint64_t frac = (uint64_t)z & ((1ull << 63) - 1);
    return (uint64_t)(z >> 63) | (frac != 0);
}

typedef struct decimal {
    uint64_t digits; /* value = digits 10^exp10 */
    int exp10;
} decimal;

static decimal without_trailing_zeros(uint64_t d, int e)
{
    while (d % 100000000 == 0) /* many: short decimals like 0.05 come as 17 digits */
        d /= 100000000, e += 8;
    if (d % 10000 == 0)
        d /= 10000, e += 4;
    if (d % 100 == 0)
        d /= 100, e += 2;
    if (d % 10 == 0)
        d /= 10, e += 1;
    return (decimal){d, e};
}

/* The shortest, nearest decimal in R for v = c 2^q > 0 (header comment). */
static decimal shortest_decimal(uint64_t c, int q)
{
    const int irregular = c == C_MIN_NORMAL && q > Q_MIN;
    const uint64_t out = c & 1; /* 1: R is open */
    const uint64_t cb = c << 2, cbr = cb + 2, cbl = irregular ? cb - 1 : cb - 2;
    const int k = irregular ? flog10_three_quarters_pow2(q) : flog10_pow2(q);
    const pow10_approx *g = &g_table[k - K_MIN];
    const int h = q + g->flog2 + 2; /* <= 9: cbr << h < 2^64 (checked) */
    const uint64_t vb = round_to_odd(g, cb << h);
    const uint64_t vbl = round_to_odd(g, cbl << h), vbr = round_to_odd(g, cbr << h);
    const uint64_t s = vb >> 2;
    /* u' = s' 10^k, w' = (s' + 10) 10^k; u' = 0 (s < 10) is never in R */
    const uint64_t sp10 = s / 10 * 10, tp10 = sp10 + 10;
    const int upin = vbl + out <= sp10 << 2, wpin = (tp10 << 2) + out <= vbr;
    if (upin != wpin)
        return without_trailing_zeros(upin ? sp10 : tp10, k);
    const uint64_t t = s + 1;
    const int uin = vbl + out <= s << 2, win = (t << 2) + out <= vbr;
    if (uin != win)
        return (decimal){uin ? s : t, k};
    /* both: compare 4v/10^k with 4 (s + 1/2); exact only when it is a tie */
    const int64_t cmp = (int64_t)(vb - ((s + t) << 1));
    return (decimal){cmp < 0 || (cmp == 0 && (s & 1) == 0) ? s : t, k};
}

/* ---- text ---------------------------------------------------------------- */

static const char two_digits[201] =
    "00010203040506070809101112131415161718192021222324252627282930313233343536373839"
    "40414243444546474849505152535455565758596061626364656667686970717273747576777879"
    "8081828384858687888990919293949596979899";

/* 10^n for n <= 19. */
static const uint64_t pow10_table[20] = {
    1ull, 10ull, 100ull, 1000ull, 10000ull, 100000ull, 1000000ull, 10000000ull,
    100000000ull, 1000000000ull, 10000000000ull, 100000000000ull, 1000000000000ull,
    10000000000000ull, 100000000000000ull, 1000000000000000ull, 10000000000000000ull,
    100000000000000000ull, 1000000000000000000ull, 10000000000000000000ull,
};

static int digit_count(uint64_t d) /* d >= 1 */
{
    const int t = (64 - __builtin_clzll(d)) * 1233 >> 12; /* ~ bits x log10 2 */
    return t + (d >= pow10_table[t]);
}

/* Exactly 8 digits of v < 10^8 (leading zeros kept) at p, two at a time
 * from a 48-bit binary fraction: y = v ceil(2^48 / 10^6) has v / 10^6 above
 * bit 48, and each multiplication of the fraction by 100 brings up the next
 * two digits (exact for every v < 10^8: checked for all of them). */
static inline void put8(char *p, uint32_t v)
{
    const uint64_t mask = (1ull << 48) - 1;
    uint64_t y = (uint64_t)v * 281474977u;
    memcpy(p, two_digits + 2 * (y >> 48), 2);
    y = (y & mask) * 100;
    memcpy(p + 2, two_digits + 2 * (y >> 48), 2);
    y = (y & mask) * 100;
    memcpy(p + 4, two_digits + 2 * (y >> 48), 2);
    y = (y & mask) * 100;
    memcpy(p + 6, two_digits + 2 * (y >> 48), 2);
}

/* The n <= 17 digits of d at p[0..n-1]; p[n..23] get scratch.  All 17
 * places are filled and one fixed-size copy moves the last n. */
static inline void put_digits(char *p, uint64_t d, int n)
{
    char buf[48];
    const uint64_t high = d / 100000000; /* < 10^9 */
    buf[7] = (char)('0' + high / 100000000);
    put8(buf + 8, (uint32_t)(high % 100000000));
    put8(buf + 16, (uint32_t)(d - high * 100000000));
    memcpy(p, buf + 24 - n, 24);
}

/* "e" and the exponent: no '+', no leading zeros. */
static char *put_exponent(char *p, int x)
{
    *p++ = 'e';
    if (x < 0) {
        *p++ = '-';
        x = -x;
    }
    if (x >= 100) {
        *p++ = (char)('0' + x / 100);
        x %= 100;
        memcpy(p, two_digits + 2 * x, 2);
        return p + 2;
    }
    if (x >= 10) {
        memcpy(p, two_digits + 2 * x, 2);
        return p + 2;
    }
    *p++ = (char)('0' + x);
    return p;
}

/* d 10^e10 in the notation dtoa.h states; p has DTOA_BUFSIZE bytes. */
static char *put_decimal(char *p, decimal dec)
{
    const int n = digit_count(dec.digits);
    const int x = n - 1 + dec.exp10; /* decimal exponent of the first digit */
    if (x < DTOA_FIXED_MIN_EXP || x > DTOA_FIXED_MAX_EXP) {
        put_digits(p + 1, dec.digits, n); /* then move d1 left of the point */
        p[0] = p[1];
        p[1] = '.';
        return put_exponent(p + (n > 1 ? n + 1 : 1), x);
    }
    if (x < 0) { /* "0.", -x - 1 zeros, the digits */
        memcpy(p, "0.000000", 8);
        put_digits(p + 1 - x, dec.digits, n);
        return p + 1 - x + n;
    }
    if (n <= x + 1) { /* an integer: zeros up to the point */
        put_digits(p, dec.digits, n);
        memset(p + n, '0', (size_t)(x + 1 - n));
        return p + x + 1;
    }
    /* the digits, then the n - x - 1 <= 16 after the point one place right
     * (whole 8- or 16-byte moves: within DTOA_BUFSIZE either way) */
    put_digits(p, dec.digits, n);
    char frac[16];
    if (n - x - 1 <= 8) {
        memcpy(frac, p + x + 1, 8);
        memcpy(p + x + 2, frac, 8);
    } else {
        memcpy(frac, p + x + 1, 16);
        memcpy(p + x + 2, frac, 16);
    }
    p[x + 1] = '.';
    return p + n + 1;
}

/* Whether v > 0, whose shortest decimal is exactly the midpoint between two
 * `digits`-digit decimals (the lower one's digits are `lower`), rounds up.
 * The shortest decimal does not say on which side of it v lies, so ask the
 * C library's exact conversion (glibc's printf: correctly rounded, ties to
 * even).  Rare: only decimals of exactly digits + 1 digits ending in 5. */
static int tie_rounds_up(double v, int digits, uint64_t lower)
{
    char text[64];
    snprintf(text, sizeof text, "%.*e", digits - 1, v);
    uint64_t got = 0;
    for (const char *c = text; *c && *c != 'e'; c++) /* skips the point, whatever the locale */
        if (*c >= '0' && *c <= '9')
            got = got * 10 + (uint64_t)(*c - '0');
    return got != lower;
}

/* dec (the shortest decimal of v > 0) rounded to `digits` significant digits
 * as v itself would round: if R held a (digits+1)-digit midpoint strictly
 * between v and dec, that midpoint would be a decimal in R at most as long
 * as dec and nearer to v, which Schubfach's choice excludes; so only a dec
 * that is itself the midpoint needs v's exact value. */
static decimal rounded(decimal dec, int digits, double v)
{
    const int n = digit_count(dec.digits);
    if (n <= digits)
        return dec;
    const uint64_t unit = pow10_table[n - digits];
    const uint64_t q = dec.digits / unit, r = dec.digits % unit;
    const int up = r > unit / 2 || (r == unit / 2 && tie_rounds_up(v, digits, q));
    return without_trailing_zeros(q + (uint64_t)up, dec.exp10 + n - digits); /* q >= 1 */
}

/* The text of v with at most `digits` (1..17) significant digits. */
static int to_text(char *dst, double v, int digits)
{
    uint64_t bits;
    memcpy(&bits, &v, sizeof bits);
    char *p = dst;
    if (bits >> 63)
        *p++ = '-';
    const int biased = (int)(bits >> 52 & 0x7FF);
    const uint64_t fraction = bits & (C_MIN_NORMAL - 1);
    if (biased == 0x7FF) { /* callers write non-finite values themselves */
        MS_INVARIANT(biased != 0x7FF);
        memcpy(dst, "null", 4);
        return 4;
    }
    if (biased == 0 && fraction == 0) {
        *p++ = '0';
        return (int)(p - dst);
    }
    const uint64_t c = biased ? fraction | C_MIN_NORMAL : fraction;
    const int q = biased ? biased - 1075 : Q_MIN;
    decimal dec;
    if (q < 0 && q > -53 && (c & ((1ull << -q) - 1)) == 0) /* an integer < 2^53 */
        dec = without_trailing_zeros(c >> -q, 0);
    else
        dec = shortest_decimal(c, q);
    if (digits < 17) /* the shortest decimal never has more than 17 */
        dec = rounded(dec, digits, fabs(v));
    return (int)(put_decimal(p, dec) - dst);
}

int dtoa_shortest(char *dst, double v)
{
    return to_text(dst, v, 17);
}

int dtoa_digits(char *dst, double v, int digits)
{
    MS_INVARIANT(digits >= 0 && digits <= 17);
    return to_text(dst, v, digits >= 1 && digits <= 17 ? digits : 17);
}

int dtoa_maxlen(int digits)
{
    /* "-d.ddde-308" is digits + 7; an integer below 10^16 with its zeros and
     * sign, "-1000000000000000", is 17; "-0.000ddd" is digits + 6 */
    if (digits < 1 || digits > 17)
        return DTOA_MAXLEN;
    return digits + 7 > 17 ? digits + 7 : 17;
}
