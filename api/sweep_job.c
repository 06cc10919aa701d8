/* sweep_job.c - see sweep_job.h. */
#include "sweep_job.h"

static const char *const status_names[] = {"queued", "running", "done", "failed", "cancelled"};

const char *sweep_job_status_name(sweep_job_status s)
{
    return (unsigned)s <= SWEEP_CANCELLED ? status_names[s] : "unknown";
}

void sweep_job_info_write_json(outbuf *b, const sweep_job_info *info)
{
    outbuf_printf(b, "{\"id\":\"%s\",\"status\":\"%s\",\"progress\":", info->id,
                  sweep_job_status_name(info->status));
    outbuf_double(b, info->progress, 0);
    outbuf_printf(b, ",\"points\":%zu,\"points_done\":%zu,\"elapsed_s\":", info->points, info->points_done);
    outbuf_double(b, info->elapsed_s, 0);
    if (info->expires_in_s >= 0) {
        outbuf_puts(b, ",\"expires_in_s\":");
        outbuf_double(b, info->expires_in_s, 0);
    }
    if (info->token[0])
        outbuf_printf(b, ",\"token\":\"%s\"", info->token);
    if (info->status == SWEEP_FAILED) {
        outbuf_puts(b, ",\"error\":");
        api_error_write_json_object(b, &info->error);
    }
    outbuf_putc(b, '}');
}
