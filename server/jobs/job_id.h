/*
 * job_id.h - a job's id: SWEEP_JOB_ID_LEN (32) lower-case hex digits, 128
 * random bits from getrandom(), so ids cannot be guessed or enumerated.
 * Shared by both job stores (job_store.h) and the jobs API's routing.
 */
#ifndef MECANUM_JOB_ID_H
#define MECANUM_JOB_ID_H

#include <stddef.h>

#include "api/sweep_job.h"

/* A new id into id (SWEEP_JOB_ID_LEN + 1 bytes, NUL-terminated).  0 or -EIO. */
int job_id_new(char *id);

/* 1 if p[0..n-1] has the form of an id (the length, hex digits), else 0. */
int job_id_valid(const char *p, size_t n);

/* A job's token (made as an id, by job_id_new) is the proof of a client
 * other than the submitter that it may delete the job.  1 if got (NULL:
 * none sent) equals want, in a time that does not depend on where they
 * differ; 0 otherwise, or if want is empty. */
int job_token_equal(const char *want, const char *got);

#endif
