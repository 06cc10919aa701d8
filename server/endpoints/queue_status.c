/* queue_status.c - see queue_status.h. */
#include "queue_status.h"

#include <string.h>

int queue_id_valid(const char *id)
{
    if (!id)
        return 0;
    size_t n = strnlen(id, QUEUE_ID_MAX + 1);
    return n >= 1 && n <= QUEUE_ID_MAX &&
           strspn(id, "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789_-") == n;
}

void queue_status_write_json(outbuf *b, pool *p, const char *client, const char *id)
{
    pool_stats st;
    pool_get_stats(p, &st);
    const double wait = pool_estimate_wait(p, client, 1);
    outbuf_printf(b, "{\"waiting\":%zu,\"running\":%zu,\"drain_per_s\":%.3g,\"est_wait_s\":%.3g",
                  st.waiting_batches, st.busy, st.batches_per_s, wait);
    if (id) {
        size_t ahead;
        double mine;
        /* the id is of the safe charset: written as is */
        if (pool_request_place(p, client, id, &ahead, &mine))
            outbuf_printf(b, ",\"request\":{\"id\":\"%s\",\"waiting\":true,\"ahead\":%zu,\"est_wait_s\":%.3g}", id,
                          ahead, mine);
        else
            outbuf_printf(b, ",\"request\":{\"id\":\"%s\",\"waiting\":false}", id);
    }
    outbuf_puts(b, "}");
}

void queue_metrics_write(outbuf *b, pool *p, budget *bud)
{
    pool_stats st;
    pool_get_stats(p, &st);
    budget_stats bs;
    budget_get_stats(bud, &bs);
    outbuf_printf(b,
                  "# HELP mecanum_budget_limit_bytes Memory budget of all requests (--memory-budget).\n"
                  "# TYPE mecanum_budget_limit_bytes gauge\nmecanum_budget_limit_bytes %zu\n"
                  "# HELP mecanum_budget_used_bytes Bytes reserved by requests now.\n"
                  "# TYPE mecanum_budget_used_bytes gauge\nmecanum_budget_used_bytes %zu\n"
                  "# HELP mecanum_budget_peak_bytes Most bytes reserved at once since start.\n"
                  "# TYPE mecanum_budget_peak_bytes gauge\nmecanum_budget_peak_bytes %zu\n"
                  "# HELP mecanum_queue_waiting_requests Requests (and sweep points) not started.\n"
                  "# TYPE mecanum_queue_waiting_requests gauge\nmecanum_queue_waiting_requests %zu\n"
                  "# HELP mecanum_queue_drain_per_second Requests finished per busy second, recently.\n"
                  "# TYPE mecanum_queue_drain_per_second gauge\nmecanum_queue_drain_per_second %.6g\n",
                  bs.limit, bs.used, bs.peak, st.waiting_batches, st.batches_per_s);
}
