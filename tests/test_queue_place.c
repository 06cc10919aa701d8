/*
 * A waiting request's own place over real sockets (GET /api/v1/queue?id=,
 * server/endpoints/queue_status.h): one worker held by a slow simulation; client A
 * queues a1 then a2, client B then b1 (clients told apart by
 * X-Forwarded-For behind --trusted-proxy 127.0.0.1).  Deficit round robin
 * serves a1, b1, a2 (B joins the round after A; each light request is
 * charged one quantum, one per turn), so the places are a1 0, b1 1, a2 2,
 * where the order of arrival would put a2 at 1 and b1 at 2.  An id is
 * found only among the asking client's requests; answered and unknown ids
 * are "not waiting"; malformed ids get 400 naming the parameter (a POST's
 * malformed X-Request-Id is ignored).
 * Every wait is on /metrics or on a reply, never a sleep.
 */
#include <pthread.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include <cjson/cJSON.h>

#include "check.h"
#include "http_client.h"
#include "http_expect.h"

/* a single model, ~3 s of solver work unloaded (a 1 kHz sine caps the step) */
#define SLOW "{\"t_end\":60,\"samples\":3,\"torques\":{\"type\":\"sine\",\"amplitude\":[0.1,0.1,0.1,0.1],\"frequency\":[1000,1000,1000,1000]}}"
#define LIGHT "{\"torques\":{\"type\":\"constant\",\"values\":[0.05,0.25,-0.05,0.2]},\"t_end\":1,\"samples\":11}"

typedef struct post {
    int port;
    const char *body, *client, *id;
    long status;
} post;

static void *do_post(void *arg)
{
    post *p = arg;
    char xff[64], rid[96];
    snprintf(xff, sizeof xff, "X-Forwarded-For: %s", p->client);
    snprintf(rid, sizeof rid, "X-Request-Id: %s", p->id ? p->id : "");
    const char *h[] = {"Content-Type: application/json", xff, p->id ? rid : NULL, NULL};
    http_reply r;
    p->status = -1;
    if (http_request(p->port, "POST", "/api/v1/simulate", p->body, h, &r) == 0) {
        p->status = r.status;
        http_reply_free(&r);
    }
    return NULL;
}

/* GET /api/v1/queue?id= as `client`: "request" of the reply, parsed into
 * *waiting and *ahead (-1 when absent). Returns the HTTP status. */
static long ask(int port, const char *client, const char *id, int *waiting, long *ahead, double *wait_s)
{
    char path[256], xff[64];
    snprintf(path, sizeof path, "/api/v1/queue?id=%s", id);
    snprintf(xff, sizeof xff, "X-Forwarded-For: %s", client);
    const char *h[] = {xff, NULL};
    http_reply r;
    *waiting = -1;
    *ahead = -1;
    *wait_s = -1;
    if (http_request(port, "GET", path, NULL, h, &r) != 0)
        return -1;
    cJSON *doc = cJSON_Parse(r.body);
    const cJSON *req = cJSON_GetObjectItemCaseSensitive(doc, "request");
    const cJSON *w = cJSON_GetObjectItemCaseSensitive(req, "waiting");
    const cJSON *a = cJSON_GetObjectItemCaseSensitive(req, "ahead");
    const cJSON *e = cJSON_GetObjectItemCaseSensitive(req, "est_wait_s");
    const cJSON *echo = cJSON_GetObjectItemCaseSensitive(req, "id");
    if (cJSON_IsBool(w))
        *waiting = cJSON_IsTrue(w);
    if (cJSON_IsNumber(a))
        *ahead = (long)a->valuedouble;
    if (cJSON_IsNumber(e))
        *wait_s = e->valuedouble;
    if (r.status == 200)
        CHECK(cJSON_IsString(echo) && strcmp(echo->valuestring, id) == 0);
    cJSON_Delete(doc);
    long status = r.status;
    http_reply_free(&r);
    return status;
}

int main(int argc, char **argv)
{
    if (argc < 2) {
        fprintf(stderr, "usage: test_queue_place SERVER\n");
        return 2;
    }
    test_server s;
    /* --preempt 0: the slow run must hold the only worker while the others
     * wait (with preemption they would run in its place at once) */
    const char *args[] = {"--workers", "1", "--trusted-proxy", "127.0.0.1", "--deadline", "120", "--preempt", "0",
                          "--quiet", NULL};
    CHECK(server_spawn(&s, argv[1], args) == 0);

    post blocker = {.port = s.port, .body = SLOW, .client = "10.0.0.1"};
    post a1 = {.port = s.port, .body = LIGHT, .client = "10.0.0.1", .id = "a1-Xy_9"};
    post a2 = {.port = s.port, .body = LIGHT, .client = "10.0.0.1", .id = "a2"};
    post b1 = {.port = s.port, .body = LIGHT, .client = "10.0.0.2", .id = "b1"};
    pthread_t tb, t1, t2, t3;
    pthread_create(&tb, NULL, do_post, &blocker);
    CHECK(http_metric_await_at_least(s.port, "mecanum_workers_busy", 1, 30) >= 1);
    /* one at a time, so the arrival order is known */
    pthread_create(&t1, NULL, do_post, &a1);
    CHECK(http_metric_await_at_least(s.port, "mecanum_queue_waiting_requests", 1, 30) >= 1);
    pthread_create(&t2, NULL, do_post, &a2);
    CHECK(http_metric_await_at_least(s.port, "mecanum_queue_waiting_requests", 2, 30) >= 2);
    pthread_create(&t3, NULL, do_post, &b1);
    CHECK(http_metric_await_at_least(s.port, "mecanum_queue_waiting_requests", 3, 30) >= 3);

    int waiting;
    long ahead;
    double wait_s;
    CHECK(ask(s.port, "10.0.0.1", "a1-Xy_9", &waiting, &ahead, &wait_s) == 200 && waiting == 1 && ahead == 0);
    CHECK(wait_s >= 0);
    CHECK(ask(s.port, "10.0.0.2", "b1", &waiting, &ahead, &wait_s) == 200 && waiting == 1 && ahead == 1);
    CHECK(ask(s.port, "10.0.0.1", "a2", &waiting, &ahead, &wait_s) == 200 && waiting == 1 && ahead == 2);
    /* another client's id, or one never sent: not waiting (for this asker) */
    CHECK(ask(s.port, "10.0.0.1", "b1", &waiting, &ahead, &wait_s) == 200 && waiting == 0 && ahead == -1);
    CHECK(ask(s.port, "10.0.0.1", "zz", &waiting, &ahead, &wait_s) == 200 && waiting == 0);
    /* malformed ids: 400 naming the parameter; a POST's is ignored */
    CHECK(ask(s.port, "10.0.0.1", "a%20b", &waiting, &ahead, &wait_s) == 400);
    char long_id[80];
    memset(long_id, 'x', 65);
    long_id[65] = '\0';
    CHECK(ask(s.port, "10.0.0.1", long_id, &waiting, &ahead, &wait_s) == 400);
    {
        http_reply r;
        const char *h[] = {"Content-Type: application/json", "X-Request-Id: no/slash", NULL};
        CHECK(http_request(s.port, "POST", "/api/v1/simulate", LIGHT, h, &r) == 0);
        CHECK(r.status == 200); /* an id not of our form is ignored (tests/test_strict_http.c) */
        http_reply_free(&r);
        CHECK(http_request(s.port, "GET", "/api/v1/queue?id=a%2Fb", NULL, NULL, &r) == 0);
        CHECK(r.status == 400 && strstr(r.body, "\"field\":\"id\"") != NULL);
        http_reply_free(&r);
    }

    pthread_join(tb, NULL);
    pthread_join(t1, NULL);
    pthread_join(t2, NULL);
    pthread_join(t3, NULL);
    CHECK(blocker.status == 200 && a1.status == 200 && a2.status == 200 && b1.status == 200);
    /* answered: not waiting any more */
    CHECK(ask(s.port, "10.0.0.1", "a1-Xy_9", &waiting, &ahead, &wait_s) == 200 && waiting == 0);
    CHECK(server_terminate(&s) == 0);
    return check_summary("test_queue_place");
}
