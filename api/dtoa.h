/*
 * dtoa.h - doubles to the shortest decimal text that reads back to the same
 * double (what JSON.stringify and repr() print), fast.
 *
 * Method, for normal doubles v = m 2^e in [1e-6, 2^53) (the values of a
 * trajectory): scale by 10^k (k = 16 - floor(log10 v), 0 <= k <= 22) in
 * exact 128-bit integer arithmetic, so that the rounding interval of v,
 * (v - ulp/2, v + ulp/2), becomes an integer interval [lo, hi] of 17-18
 * digit numbers; then drop trailing digits while some multiple of 10^t
 * stays inside it, and take the one nearest v.  Every step is exact, so the
 * result always reads back to v (the interval bounds are exclusive, which is
 * safe for either rounding of a tie).  Other values (zero, subnormals,
 * tiny or huge magnitudes) take a slower exact path through snprintf.
 *
 * Output is valid JSON: fixed notation for decimal exponents -7..20,
 * otherwise d.ddde[-]x (e.g. "0.1", "123.456", "1e-07", "1.5e+25" style:
 * "1.5e25").  Non-finite values are the caller's business.
 */
#ifndef MECANUM_DTOA_H
#define MECANUM_DTOA_H

#ifdef __cplusplus
extern "C" {
#endif

#define DTOA_BUFSIZE 32
/* Longest text dtoa_shortest writes: "-2.2250738585072014e-308". */
#define DTOA_MAXLEN 24

/* Writes the text of finite v into dst (>= DTOA_BUFSIZE bytes, not
 * NUL-terminated); returns its length. */
int dtoa_shortest(char *dst, double v);

/* The reference: shortest of %.15g, %.16g, %.17g that reads back (slow). */
int dtoa_shortest_slow(char *dst, double v);

#ifdef __cplusplus
}
#endif
#endif
