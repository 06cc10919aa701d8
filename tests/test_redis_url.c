/* test_redis_url.c - the --redis URL parser: every part, defaults, and the
 * URLs it must refuse with a reason. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "../server/jobs/redis/client/redis_url.h"
#include "check.h"

static void accepts(const char *text, const char *user, const char *pw, const char *host, int port, int db)
{
    redis_url u;
    char why[160] = "";
    int rc = redis_url_parse(text, &u, why, sizeof why);
    CHECK(rc == 0);
    if (rc != 0) {
        fprintf(stderr, "  %s refused: %s\n", text, why);
        return;
    }
    CHECK(strcmp(u.user, user) == 0);
    CHECK(strcmp(u.password, pw) == 0);
    CHECK(strcmp(u.host, host) == 0);
    CHECK(u.port == port);
    CHECK(u.db == db);
}

/* Refused, with a reason that contains `about`. */
static void refuses(const char *text, const char *about)
{
    redis_url u;
    char why[160] = "";
    CHECK(redis_url_parse(text, &u, why, sizeof why) != 0);
    CHECK(strstr(why, about) != NULL);
    if (!strstr(why, about))
        fprintf(stderr, "  %s: reason '%s' does not mention '%s'\n", text ? text : "(null)", why, about);
}

/* The password file's content (text) into the URL's password, or refused
 * with a reason containing `about` (about NULL: accepted). */
static void password_file(const char *text, const char *want, const char *about)
{
    char path[] = "/tmp/mecanum-redis-pw-XXXXXX";
    const int fd = mkstemp(path);
    CHECK(fd >= 0 && write(fd, text, strlen(text)) == (ssize_t)strlen(text));
    if (fd >= 0)
        close(fd);
    redis_url u;
    char why[160] = "";
    CHECK(redis_url_parse("redis://app:old@redis", &u, why, sizeof why) == 0);
    const int rc = redis_url_password_file(path, &u, why, sizeof why);
    unlink(path);
    if (!about) {
        CHECK(rc == 0 && strcmp(u.password, want) == 0 && strcmp(u.user, "app") == 0);
    } else {
        CHECK(rc != 0 && strstr(why, about) != NULL);
        CHECK(!strstr(why, text)); /* never the content */
    }
}

int main(void)
{
    accepts("redis://localhost", "", "", "localhost", 6379, 0);
    accepts("redis://redis:6380", "", "", "redis", 6380, 0);
    accepts("redis://10.0.0.5:6379/3", "", "", "10.0.0.5", 6379, 3);
    accepts("redis://:s3cret@redis/1", "", "s3cret", "redis", 6379, 1);
    accepts("redis://s3cret@redis", "", "s3cret", "redis", 6379, 0);
    accepts("redis://app:pa:ss@redis.example.org:7000/2", "app", "pa:ss", "redis.example.org", 7000, 2);
    accepts("redis://app:p@ss@redis:7000", "app", "p@ss", "redis", 7000, 0); /* the last '@' ends it */
    accepts("redis://[::1]:6390/0", "", "", "::1", 6390, 0);
    /* percent-decoded (issue 23): a password with '/' (raw or %2F), '%' and '@' */
    accepts("redis://:a%2Fb%25c%40d@redis:6380/2", "", "a/b%c@d", "redis", 6380, 2);
    accepts("redis://:pa/ss@redis/1", "", "pa/ss", "redis", 6379, 1);
    accepts("redis://app%3Aone:x@redis", "app:one", "x", "redis", 6379, 0);
    refuses("redis://:bad%2@redis", "password");
    refuses("redis://:bad%zz@redis", "password");
    refuses("redis://:nul%00@redis", "password");
    refuses("redis://u%4:pw@redis", "user");
    accepts("redis://[fd00::5]", "", "", "fd00::5", 6379, 0);

    refuses("http://localhost:6379", "redis://");
    refuses("rediss://localhost", "redis://");
    refuses("localhost:6379", "redis://");
    refuses(NULL, "redis://");
    refuses("redis://", "host is empty");
    refuses("redis://:6379", "host is empty");
    refuses("redis://host:0", "port");
    refuses("redis://host:65536", "port");
    refuses("redis://host:63a9", "port");
    refuses("redis://host:", "port");
    refuses("redis://host/x", "database");
    refuses("redis://host/", "database");
    refuses("redis://host/-1", "database");
    refuses("redis://:@host", "password");
    accepts("redis://app:@redis", "app", "", "redis", 6379, 0); /* its password from a file */
    refuses("redis://[::1", "']'");
    refuses("redis://[::1]x", "':port'");
    refuses("redis://a b:6379", "host");

    password_file("s3/cr@t%41\n", "s3/cr@t%41", NULL); /* as written: no decoding in a file */
    password_file("crlf\r\n", "crlf", NULL);
    password_file("no-newline", "no-newline", NULL);
    password_file("\n", NULL, "empty");
    password_file("two\nlines\n", NULL, "line");
    redis_url u;
    char why[160] = "";
    CHECK(redis_url_password_file("/nonexistent/pw", &u, why, sizeof why) != 0 && strstr(why, "cannot open"));
    return check_summary("test_redis_url");
}
