/*
 * redis_url.h - parses the --redis / MECANUM_REDIS address:
 *
 *   redis://[[user]:password@]host[:port][/db]   or   redis://user:@host...
 *
 * host is a name, an IPv4 address or a bracketed IPv6 address ([::1]);
 * port defaults to 6379 and db to 0.  user and password are
 * percent-decoded (%2F is '/', %40 '@', %25 '%'); the last '@' ends the
 * password, so it may also contain '@', ':' and '/' as written; the user
 * may not contain ':' as written.  "user:" with no password names the ACL
 * user of a password given in a file (redis_url_password_file).  No other scheme (rediss://, unix://) is
 * accepted: TLS and sockets are not built in.
 *
 * No allocation, no shared state: safe from any thread.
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

/* --redis-password-file: the password is the file's content, one trailing
 * newline (or CRLF) dropped, as a secret mounted from Docker or
 * Kubernetes holds it; it replaces the URL's (the URL's user stays).
 * 0, or a negative errno with the reason in why (never the content). */
int redis_url_password_file(const char *path, redis_url *u, char *why, unsigned why_len);

#endif
