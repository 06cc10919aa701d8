/*
 * sweep_job.h - the wire form of a sweep job's status
 * (GET /api/v1/jobs/{id}, the 202 answer of POST /api/v1/sweep):
 *
 *   {"id", "status": "queued"|"running"|"done"|"failed"|"cancelled",
 *    "progress": 0..1, "points", "points_done", "elapsed_s",
 *    ["expires_in_s"] (finished jobs), ["error": {code, message, field}] (failed)}
 *
 * The jobs themselves (threads, table, expiry) are server/jobs/sweep_jobs.h's.
 */
#ifndef MECANUM_SWEEP_JOB_H
#define MECANUM_SWEEP_JOB_H

#include <stddef.h>

#include "api_error.h"
#include "outbuf.h"

#define SWEEP_JOB_ID_LEN 32 /* hex digits of 128 random bits */

typedef enum sweep_job_status {
    SWEEP_QUEUED = 0, SWEEP_RUNNING, SWEEP_DONE, SWEEP_FAILED, SWEEP_CANCELLED
} sweep_job_status;

typedef struct sweep_job_info {
    char id[SWEEP_JOB_ID_LEN + 1];
    sweep_job_status status;
    size_t points, points_done;
    double progress;       /* points_done / points */
    double elapsed_s;      /* since submission, or until it finished */
    double expires_in_s;   /* finished jobs: until forgotten; else < 0 */
    api_error error;       /* SWEEP_FAILED: why */
    char token[SWEEP_JOB_ID_LEN + 1]; /* set only in the reply that creates the job */
} sweep_job_info;

const char *sweep_job_status_name(sweep_job_status s);
void sweep_job_info_write_json(outbuf *b, const sweep_job_info *info);

#endif
