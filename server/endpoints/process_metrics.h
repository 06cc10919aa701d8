/*
 * process_metrics.h - the process's own figures on /metrics, named as the
 * Prometheus client libraries export them (process_cpu_seconds_total,
 * process_resident_memory_bytes, ...), plus its page faults, so that an
 * operator sees what the warm caches (sched/warm_cache.h) save.  Linux
 * only: read from getrusage(2), /proc/self/statm and /proc/self/fd; a
 * figure that cannot be read is left out rather than reported as 0.
 */
#ifndef MECANUM_PROCESS_METRICS_H
#define MECANUM_PROCESS_METRICS_H

#include "api/outbuf.h"

/* Notes the start time; call once, at start. */
void process_metrics_init(void);

void process_metrics_write(outbuf *b);

#endif
