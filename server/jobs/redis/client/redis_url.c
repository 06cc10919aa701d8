/* redis_url.c - see redis_url.h. */
#include "redis_url.h"

#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define SCHEME "redis://"

static int fail(char *why, unsigned n, const char *msg)
{
    snprintf(why, n, "%s", msg);
    return -EINVAL;
}

/* A whole decimal number in [lo, hi] made of the n chars at p. */
static int parse_number(const char *p, size_t n, long lo, long hi, int *out)
{
    if (n == 0 || n > 9)
        return -1;
    long v = 0;
    for (size_t i = 0; i < n; i++) {
        if (p[i] < '0' || p[i] > '9')
            return -1;
        v = v * 10 + (p[i] - '0');
    }
    if (v < lo || v > hi)
        return -1;
    *out = (int)v;
    return 0;
}

static int copy_part(char *dst, size_t cap, const char *src, size_t n)
{
    if (n >= cap)
        return -1;
    memcpy(dst, src, n);
    dst[n] = '\0';
    return 0;
}

static int hex_digit(char c)
{
    return c >= '0' && c <= '9' ? c - '0' : c >= 'a' && c <= 'f' ? c - 'a' + 10 : c >= 'A' && c <= 'F' ? c - 'A' + 10 : -1;
}

/* The n chars at src with each %XX decoded (RFC 3986: a user or password
 * holding '/', '@', ':' or '%' writes it so).  -1: too long for cap, -2: a
 * '%' not followed by two hex digits, or one that decodes to NUL. */
static int decode_part(char *dst, size_t cap, const char *src, size_t n)
{
    size_t o = 0;
    for (size_t i = 0; i < n; i++, o++) {
        if (o + 1 >= cap)
            return -1;
        if (src[i] != '%') {
            dst[o] = src[i];
            continue;
        }
        const int hi = i + 1 < n ? hex_digit(src[i + 1]) : -1;
        const int lo = i + 2 < n ? hex_digit(src[i + 2]) : -1;
        if (hi < 0 || lo < 0 || (hi == 0 && lo == 0))
            return -2;
        dst[o] = (char)(16 * hi + lo);
        i += 2;
    }
    dst[o] = '\0';
    return 0;
}

/* "user:password", ":password", "password" or "user:" (the password then
 * comes from --redis-password-file) (the n chars before '@'). */
static int parse_auth(const char *p, size_t n, redis_url *u, char *why, unsigned wn)
{
    const char *colon = memchr(p, ':', n);
    const char *pw = colon ? colon + 1 : p;
    const size_t user_n = colon ? (size_t)(colon - p) : 0;
    const size_t pw_n = n - (size_t)(pw - p);
    int rc = decode_part(u->user, sizeof u->user, p, user_n);
    if (rc != 0)
        return fail(why, wn, rc == -1 ? "the user name is too long" : "the user name has a '%' not followed by two hex digits (or %00)");
    if (pw_n == 0 && user_n == 0)
        return fail(why, wn, "the password before '@' is empty");
    rc = decode_part(u->password, sizeof u->password, pw, pw_n);
    if (rc != 0)
        return fail(why, wn, rc == -1 ? "the password is too long" : "the password has a '%' not followed by two hex digits (or %00)");
    return 0;
}

/* "host", "host:port", "[v6]" or "[v6]:port" (n chars). */
static int parse_host_port(const char *p, size_t n, redis_url *u, char *why, unsigned wn)
{
    const char *host = p, *port = NULL;
    size_t host_n = n;
    if (n > 0 && p[0] == '[') {
        const char *close = memchr(p, ']', n);
        if (!close)
            return fail(why, wn, "an IPv6 host needs its closing ']'");
        host = p + 1;
        host_n = (size_t)(close - host);
        if (close + 1 < p + n) {
            if (close[1] != ':')
                return fail(why, wn, "only ':port' may follow ']'");
            port = close + 2;
        }
    } else {
        const char *colon = memchr(p, ':', n);
        if (colon) {
            host_n = (size_t)(colon - p);
            port = colon + 1;
        }
    }
    if (host_n == 0)
        return fail(why, wn, "the host is empty");
    if (copy_part(u->host, sizeof u->host, host, host_n) != 0)
        return fail(why, wn, "the host name is too long");
    for (size_t i = 0; i < host_n; i++)
        if (host[i] == '@' || host[i] == '/' || host[i] == ' ' || (host[i] == ':' && p[0] != '['))
            return fail(why, wn, "the host contains a character it may not ('@', '/', ' ' or ':')");
    if (port && parse_number(port, (size_t)(p + n - port), 1, 65535, &u->port) != 0)
        return fail(why, wn, "the port must be a whole number 1..65535");
    return 0;
}

int redis_url_parse(const char *text, redis_url *u, char *why, unsigned wn)
{
    memset(u, 0, sizeof *u);
    u->port = 6379;
    if (!text || strncmp(text, SCHEME, strlen(SCHEME)) != 0)
        return fail(why, wn, "it must start with redis:// (rediss:// and unix sockets are not supported)");
    const char *p = text + strlen(SCHEME);
    const char *at = strrchr(p, '@'); /* the last '@' ends the credentials, which may hold '/' */
    const char *slash = strchr(at ? at + 1 : p, '/');
    const char *end = slash ? slash : p + strlen(p);
    if (slash) {
        if (parse_number(slash + 1, strlen(slash + 1), 0, 1 << 20, &u->db) != 0)
            return fail(why, wn, "the database after '/' must be a whole number (0, 1, ...)");
    }
    if (at) {
        int rc = parse_auth(p, (size_t)(at - p), u, why, wn);
        if (rc != 0)
            return rc;
        p = at + 1;
    }
    return parse_host_port(p, (size_t)(end - p), u, why, wn);
}

int redis_url_password_file(const char *path, redis_url *u, char *why, unsigned wn)
{
    FILE *f = fopen(path, "r");
    if (!f) {
        snprintf(why, wn, "cannot open it: %s", strerror(errno));
        return -errno;
    }
    char buf[sizeof u->password + 2];
    const size_t n = fread(buf, 1, sizeof buf - 1, f);
    const int bad = ferror(f) || !feof(f);
    fclose(f);
    if (bad)
        return fail(why, wn, "it cannot be read whole, or is longer than a password may be");
    size_t len = n;
    if (len > 0 && buf[len - 1] == '\n') /* one line, as `echo` and secrets write it */
        len--;
    if (len > 0 && buf[len - 1] == '\r')
        len--;
    if (len == 0)
        return fail(why, wn, "it is empty");
    if (memchr(buf, '\0', len) || memchr(buf, '\n', len))
        return fail(why, wn, "it holds more than one line (or a NUL byte)");
    if (copy_part(u->password, sizeof u->password, buf, len) != 0)
        return fail(why, wn, "the password is too long");
    return 0;
}
