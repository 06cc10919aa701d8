/*
 * dtoa.h - a double as the shortest decimal text that reads back to it.
 *
 * What dtoa_shortest writes for a finite v (tests/test_dtoa.c checks every
 * clause against an oracle built on the C library's exact conversions):
 *  - Digits: the fewest significant digits n with which some decimal reads
 *    back to v (strtod, round to nearest); of the n-digit decimals that do,
 *    the one nearest to v; of two equally near, the one whose last digit is
 *    even.  (The digits ECMA-262's Number::toString specifies.)
 *  - Notation, with v = d1.d2...dn x 10^X:
 *      DTOA_FIXED_MIN_EXP <= X <= DTOA_FIXED_MAX_EXP (-4..15): plain digits,
 *        with a point only if there is a fraction, nothing after its last
 *        nonzero digit: "0.0001", "0.1", "123.456", "1000",
 *        "9007199254740992" (so every integer up to 2^53 prints as one);
 *      otherwise: d1, then "." and d2...dn if n > 1, then "e", "-" if
 *        X < 0, and X without leading zeros or "+": "1e-5", "2.5e-300",
 *        "1e16", "1.7976931348623157e308", "5e-324".
 *    Negative values (and -0) start with "-"; zero is "0", minus zero "-0".
 * Every output is a JSON number (RFC 8259 section 6) of at most DTOA_MAXLEN
 * bytes.  Non-finite values are the caller's business (JSON has none): an
 * invariant failure, answered with "null".
 *
 * Method: Schubfach (Giulietti 2020), see dtoa.c.  Thread-safe: a table
 * built before main, read-only afterwards.
 */
#ifndef MECANUM_DTOA_H
#define MECANUM_DTOA_H

#ifdef __cplusplus
extern "C" {
#endif

/* Room dst must have: the text plus scratch the writer may scribble on. */
#define DTOA_BUFSIZE 32
/* Longest text: sign, 17 digits, point, "e-", 3 exponent digits, as in
 * "-2.2250738585072014e-308" (fixed notation is at most 23: "-0.000" and
 * 17 digits). */
#define DTOA_MAXLEN 24
/* Decimal exponents of the first digit written in fixed notation. */
#define DTOA_FIXED_MIN_EXP (-4)
#define DTOA_FIXED_MAX_EXP 15

/* Writes the text of v into dst (>= DTOA_BUFSIZE bytes; not NUL-terminated)
 * and returns its length, <= DTOA_MAXLEN. */
int dtoa_shortest(char *dst, double v);

/* The text of v with at most `digits` (1..17) significant digits: the
 * shortest one (above) if it has that few, else v rounded to `digits`
 * digits as its exact binary value rounds (ties to even), trailing zeros
 * dropped; in the notation above ("0.1235", "1.2e-7", "1000").  Either way
 * it reads back within half a unit of v's digits-th digit.  Returns the
 * length, <= dtoa_maxlen(digits).  digits 0 (or 17) is dtoa_shortest. */
int dtoa_digits(char *dst, double v, int digits);
/* Longest text dtoa_digits writes with `digits` (0: DTOA_MAXLEN). */
int dtoa_maxlen(int digits);

#ifdef __cplusplus
}
#endif
#endif
