/* http_client.c - see http_client.h. */
#define _GNU_SOURCE /* strcasestr */
#include "http_client.h"

#include <arpa/inet.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>

#include <cjson/cJSON.h>
#include <curl/curl.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

int server_spawn(test_server *s, const char *binary, const char *const *args)
{
    static int seq;
    snprintf(s->port_file, sizeof s->port_file, "/tmp/mecanum-test-%d-%d.port", (int)getpid(), seq++);
    unlink(s->port_file);
    const char *argv[64];
    int n = 0;
    argv[n++] = binary;
    for (int i = 0; args && args[i] && n < 58; i++)
        argv[n++] = args[i];
    argv[n++] = "--port";
    argv[n++] = "0";
    argv[n++] = "--port-file";
    argv[n++] = s->port_file;
    argv[n] = NULL;
    s->pid = fork();
    if (s->pid < 0)
        return -1;
    if (s->pid == 0) {
        execv(binary, (char *const *)argv);
        _exit(127);
    }
    for (int i = 0; i < 500; i++) { /* up to 5 s */
        FILE *f = fopen(s->port_file, "r");
        if (f) {
            int port = 0;
            int ok = fscanf(f, "%d", &port) == 1 && port > 0;
            fclose(f);
            if (ok) {
                s->port = port;
                return 0;
            }
        }
        int st;
        if (waitpid(s->pid, &st, WNOHANG) == s->pid)
            return -1;
        usleep(10000);
    }
    return -1;
}

int server_terminate(test_server *s)
{
    kill(s->pid, SIGTERM);
    int st = 0;
    if (waitpid(s->pid, &st, 0) != s->pid)
        return -1;
    unlink(s->port_file);
    return WIFEXITED(st) ? WEXITSTATUS(st) : -1;
}

typedef struct sink {
    char *data;
    size_t len, cap;
    char *headers;
    size_t hlen, hcap;
} sink;

static size_t on_body(char *p, size_t size, size_t n, void *ud)
{
    sink *s = ud;
    size_t k = size * n;
    if (s->len + k + 1 > s->cap) { /* geometric growth: replies reach 100+ MB */
        size_t cap = s->cap ? s->cap : 16384;
        while (cap < s->len + k + 1)
            cap *= 2;
        char *q = realloc(s->data, cap);
        if (!q)
            return 0;
        s->data = q;
        s->cap = cap;
    }
    memcpy(s->data + s->len, p, k);
    s->len += k;
    s->data[s->len] = '\0';
    return k;
}

static size_t on_header(char *p, size_t size, size_t n, void *ud)
{
    sink *s = ud;
    size_t k = size * n;
    if (s->hlen + k + 1 < s->hcap) {
        memcpy(s->headers + s->hlen, p, k);
        s->hlen += k;
        s->headers[s->hlen] = '\0';
    }
    return k;
}

int http_request(int port, const char *method, const char *path, const char *body,
                 const char *const *extra_headers, http_reply *r)
{
    memset(r, 0, sizeof *r);
    CURL *c = curl_easy_init();
    if (!c)
        return -1;
    char url[2048];
    snprintf(url, sizeof url, "http://127.0.0.1:%d%s", port, path);
    sink s = {.headers = r->headers, .hcap = sizeof r->headers};
    struct curl_slist *hl = NULL;
    for (int i = 0; extra_headers && extra_headers[i]; i++)
        hl = curl_slist_append(hl, extra_headers[i]);
    curl_easy_setopt(c, CURLOPT_URL, url);
    curl_easy_setopt(c, CURLOPT_PATH_AS_IS, 1L);
    curl_easy_setopt(c, CURLOPT_CUSTOMREQUEST, method);
    if (strcmp(method, "HEAD") == 0)
        curl_easy_setopt(c, CURLOPT_NOBODY, 1L);
    if (body) {
        curl_easy_setopt(c, CURLOPT_POSTFIELDS, body);
        curl_easy_setopt(c, CURLOPT_POSTFIELDSIZE, (long)strlen(body));
    }
    curl_easy_setopt(c, CURLOPT_HTTPHEADER, hl);
    curl_easy_setopt(c, CURLOPT_WRITEFUNCTION, on_body);
    curl_easy_setopt(c, CURLOPT_WRITEDATA, &s);
    curl_easy_setopt(c, CURLOPT_HEADERFUNCTION, on_header);
    curl_easy_setopt(c, CURLOPT_HEADERDATA, &s);
    curl_easy_setopt(c, CURLOPT_TIMEOUT, 300L); /* a hang detector, not a timing check */
    curl_easy_setopt(c, CURLOPT_NOSIGNAL, 1L);
    CURLcode rc = curl_easy_perform(c);
    r->curl_code = (int)rc;
    if (rc == CURLE_OK) {
        curl_easy_getinfo(c, CURLINFO_RESPONSE_CODE, &r->status);
        curl_easy_getinfo(c, CURLINFO_TOTAL_TIME, &r->seconds);
    }
    r->body = s.data ? s.data : calloc(1, 1);
    r->len = s.len;
    curl_slist_free_all(hl);
    curl_easy_cleanup(c);
    return rc == CURLE_OK ? 0 : -1;
}

int http_post_json(int port, const char *path, const char *body, http_reply *r)
{
    static const char *const h[] = {"Content-Type: application/json", NULL};
    return http_request(port, "POST", path, body, h, r);
}

void http_reply_free(http_reply *r)
{
    free(r->body);
    r->body = NULL;
}

int http_header(const http_reply *r, const char *name, char *value, size_t cap)
{
    size_t n = strlen(name);
    for (const char *line = r->headers; *line;) {
        const char *end = strstr(line, "\r\n");
        size_t len = end ? (size_t)(end - line) : strlen(line);
        if (len > n && strncasecmp(line, name, n) == 0 && line[n] == ':') {
            const char *v = line + n + 1;
            while (*v == ' ')
                v++;
            size_t vl = len - (size_t)(v - line);
            if (vl >= cap)
                vl = cap - 1;
            memcpy(value, v, vl);
            value[vl] = '\0';
            return 0;
        }
        line += len + (end ? 2 : 0);
        if (!end)
            break;
    }
    return -1;
}

const char *http_error_code(const http_reply *r, char *buf, size_t cap)
{
    cJSON *j = cJSON_ParseWithLength(r->body, r->len);
    cJSON *code = cJSON_GetObjectItem(cJSON_GetObjectItem(j, "error"), "code");
    snprintf(buf, cap, "%s", cJSON_IsString(code) ? code->valuestring : "(none)");
    cJSON_Delete(j);
    return buf;
}

long http_metric(int port, const char *name)
{
    http_reply r;
    if (http_request(port, "GET", "/metrics", NULL, NULL, &r) != 0)
        return -1;
    char key[128];
    snprintf(key, sizeof key, "\n%s ", name);
    const char *p = strstr(r.body, key);
    long v = p ? atol(p + strlen(key)) : -1;
    http_reply_free(&r);
    return v;
}

double http_mono_s(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

/* sign +1: wait for v >= bound; -1: for 0 <= v <= bound. */
static long await_metric(int port, const char *name, long bound, int sign, double limit_s)
{
    const double until = http_mono_s() + limit_s;
    const struct timespec tick = {0, 10 * 1000 * 1000};
    long v = -1;
    for (;;) {
        v = http_metric(port, name);
        if (sign > 0 ? v >= bound : (v >= 0 && v <= bound))
            return v;
        if (http_mono_s() >= until)
            break;
        nanosleep(&tick, NULL);
    }
    fprintf(stderr, "  %s is %ld after %g s, waited for %s %ld\n", name, v, limit_s, sign > 0 ? ">=" : "<=", bound);
    return v;
}

long http_metric_await_at_least(int port, const char *name, long at_least, double limit_s)
{
    return await_metric(port, name, at_least, +1, limit_s);
}

long http_metric_await_at_most(int port, const char *name, long at_most, double limit_s)
{
    return await_metric(port, name, at_most, -1, limit_s);
}

/* ---- raw sockets, for what libcurl will not send ---- */

int raw_connect(const char *src, int port)
{
    int fd = socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0);
    if (fd < 0)
        return -1;
    if (src) {
        struct sockaddr_in s = {.sin_family = AF_INET};
        inet_pton(AF_INET, src, &s.sin_addr);
        if (bind(fd, (struct sockaddr *)&s, sizeof s) != 0) {
            close(fd);
            return -1;
        }
    }
    struct sockaddr_in a = {.sin_family = AF_INET, .sin_port = htons((uint16_t)port)};
    inet_pton(AF_INET, "127.0.0.1", &a.sin_addr);
    if (connect(fd, (struct sockaddr *)&a, sizeof a) != 0) {
        close(fd);
        return -1;
    }
    return fd;
}

/* Reads one HTTP reply (head + Content-Length body) from fd into buf.
 * Returns its status, 0 if the connection closed or timed out first. */
int raw_read_reply(int fd, double timeout_s, char *buf, size_t cap)
{
    size_t got = 0, want = 0;
    double until = http_mono_s() + timeout_s;
    while (got + 1 < cap && http_mono_s() < until && (want == 0 || got < want)) {
        struct pollfd p = {.fd = fd, .events = POLLIN};
        if (poll(&p, 1, 100) <= 0)
            continue;
        ssize_t r = recv(fd, buf + got, cap - 1 - got, 0);
        if (r <= 0)
            break;
        got += (size_t)r;
        buf[got] = '\0';
        char *end = strstr(buf, "\r\n\r\n");
        const char *cl = strcasestr(buf, "\r\nContent-Length:");
        if (end && want == 0)
            want = (size_t)(end + 4 - buf) + (cl && cl < end ? strtoul(cl + 17, NULL, 10) : 0);
    }
    buf[got] = '\0';
    if (want == 0 || got < want || strncmp(buf, "HTTP/1.", 7) != 0)
        return 0;
    return atoi(buf + 9);
}

/* Sends all of data; 0, or -1 if the server stopped reading or reset. */
int raw_send_all(int fd, const char *data, size_t len)
{
    for (size_t off = 0; off < len;) {
        ssize_t w = send(fd, data + off, len - off, MSG_NOSIGNAL);
        if (w <= 0)
            return -1;
        off += (size_t)w;
    }
    return 0;
}


int raw_request_from(const char *src, int port, const char *method, const char *path, const char *headers,
                     char *reply, size_t cap)
{
    char req[1024];
    const int n = snprintf(req, sizeof req, "%s %s HTTP/1.1\r\nHost: x\r\n%sConnection: close\r\n\r\n", method,
                           path, headers ? headers : "");
    const int fd = n > 0 && (size_t)n < sizeof req ? raw_connect(src, port) : -1;
    int status = 0;
    if (fd >= 0 && raw_send_all(fd, req, (size_t)n) == 0)
        status = raw_read_reply(fd, 60, reply, cap);
    if (fd >= 0)
        close(fd);
    return status;
}

long raw_drain_until_closed(int fd, double timeout_s)
{
    char buf[1 << 14];
    long total = 0;
    const double until = http_mono_s() + timeout_s;
    while (http_mono_s() < until) {
        struct pollfd p = {.fd = fd, .events = POLLIN};
        if (poll(&p, 1, 100) <= 0)
            continue;
        const ssize_t r = recv(fd, buf, sizeof buf, 0);
        if (r <= 0)
            return total;
        total += r;
    }
    return -1;
}

int raw_post_tries(const char *src, int port, const char *path, const char *body, int tries, double limit_s,
                   double timeout_s, double *worst)
{
    char reply[1 << 16], head[1024];
    int served = 0;
    *worst = 0;
    for (int k = 0; k < tries; k++) {
        const double t0 = http_mono_s();
        const int n = snprintf(head, sizeof head, "POST %s HTTP/1.1\r\nHost: x\r\nContent-Type: application/json\r\n"
                               "Content-Length: %zu\r\n\r\n", path, strlen(body));
        const int fd = raw_connect(src, port);
        const int st = fd >= 0 && raw_send_all(fd, head, (size_t)n) == 0 && raw_send_all(fd, body, strlen(body)) == 0
                           ? raw_read_reply(fd, timeout_s, reply, sizeof reply)
                           : 0;
        const double secs = http_mono_s() - t0;
        served += st == 200 && secs < limit_s;
        *worst = secs > *worst ? secs : *worst;
        if (fd >= 0)
            close(fd);
    }
    return served;
}
