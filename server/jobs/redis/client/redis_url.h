/*
 * redis_url.h - parses the --redis / MECANUM_REDIS address:
 *
 *   redis://[[user]:password@]host[:port][/db]
 *
 * host is a name, an IPv4 address or a bracketed IPv6 address ([::1]);
 * port defaults to 6379 and db to 0.  user and password are taken as
 * written (no percent-decoding); the last '@' ends the password, so it may
 * contain '@' and ':' but not '/'; the user may contain neither ':' nor '/'.  No other scheme (rediss://, unix://) is accepted:
 * TLS and sockets are not built in.
 *
 * Pure function, no allocation: safe from any thread.
 */
#ifndef MECANUM_REDIS_URL_H
#define MECANUM_REDIS_URL_H

typedef struct redis_url {
    char user[128];     /* empty: no ACL user (AUTH password, or no AUTH) */
    char password[256]; /* empty: no AUTH */
    char host[256];
    int port;
    int db;
} redis_url;

/* Fills *out.  Returns 0, or -EINVAL with a one-line reason in why
 * (why_len bytes) naming the part that is wrong. */
int redis_url_parse(const char *text, redis_url *out, char *why, unsigned why_len);

#endif
