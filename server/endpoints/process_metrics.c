/* process_metrics.c - see process_metrics.h. */
#include "process_metrics.h"

#include <dirent.h>
#include <stdio.h>
#include <sys/resource.h>
#include <time.h>
#include <unistd.h>

static double start_time_s;

void process_metrics_init(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_REALTIME, &ts);
    start_time_s = (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static void gauge(outbuf *b, const char *name, const char *type, const char *help, double v)
{
    outbuf_printf(b, "# HELP %s %s\n# TYPE %s %s\n%s %.17g\n", name, help, name, type, name, v);
}

static void write_rusage(outbuf *b)
{
    struct rusage ru;
    if (getrusage(RUSAGE_SELF, &ru) != 0)
        return;
    const double cpu = (double)ru.ru_utime.tv_sec + 1e-6 * (double)ru.ru_utime.tv_usec +
                       (double)ru.ru_stime.tv_sec + 1e-6 * (double)ru.ru_stime.tv_usec;
    gauge(b, "process_cpu_seconds_total", "counter", "User and system CPU time of the process, in seconds.", cpu);
    gauge(b, "process_minor_page_faults_total", "counter",
          "Page faults served without I/O (a first touch of fresh memory is one).", (double)ru.ru_minflt);
    gauge(b, "process_major_page_faults_total", "counter", "Page faults that needed I/O.", (double)ru.ru_majflt);
}

static void write_memory(outbuf *b)
{
    FILE *f = fopen("/proc/self/statm", "r");
    unsigned long size = 0, resident = 0;
    const int ok = f && fscanf(f, "%lu %lu", &size, &resident) == 2;
    if (f)
        fclose(f);
    if (!ok)
        return;
    const double page = (double)sysconf(_SC_PAGESIZE);
    gauge(b, "process_virtual_memory_bytes", "gauge", "Virtual memory size in bytes.", (double)size * page);
    gauge(b, "process_resident_memory_bytes", "gauge", "Resident memory size in bytes.", (double)resident * page);
}

static void write_fds(outbuf *b)
{
    DIR *d = opendir("/proc/self/fd");
    if (d) {
        long n = -1; /* the directory's own descriptor is listed too */
        for (struct dirent *e; (e = readdir(d));)
            n += e->d_name[0] != '.';
        closedir(d);
        gauge(b, "process_open_fds", "gauge", "Number of open file descriptors.", (double)n);
    }
    struct rlimit rl;
    if (getrlimit(RLIMIT_NOFILE, &rl) == 0 && rl.rlim_cur != RLIM_INFINITY)
        gauge(b, "process_max_fds", "gauge", "Maximum number of open file descriptors.", (double)rl.rlim_cur);
}

void process_metrics_write(outbuf *b)
{
    write_rusage(b);
    write_memory(b);
    write_fds(b);
    gauge(b, "process_start_time_seconds", "gauge", "Start time of the server since the Unix epoch, in seconds.",
          start_time_s);
}
