/*
 * mecanum-server - the simulation API and the explorer page over HTTP.
 * See server/README.md for the design and http/config.c (--help) for the options.
 * SIGTERM/SIGINT stop it gracefully; exit status 0 after a clean stop.
 */
#include <errno.h>
#include <malloc.h>
#include <signal.h>
#include <stdio.h>
#include <string.h>

#include "http/config.h"
#include "http_server.h"
#include "probe.h"

int main(int argc, char **argv)
{
    server_config cfg;
    if (argc >= 2 && strcmp(argv[1], "--probe") == 0) { /* health check of a running server */
        if (config_load(&cfg, 1, argv, stdout, stderr) != 0)
            return 1;
        return probe_health(cfg.port);
    }
    int rc = config_load(&cfg, argc, argv, stdout, stderr);
    if (rc == 1)
        return 0;
    if (rc != 0)
        return 2;
    /* Big blocks of the workers' requests come from their warm caches
     * (sched/warm_cache.h), with a stated cap.  What else is large (a
     * kept job's result, copies made on MHD's thread) stays mmapped, so
     * a freed one goes back to the system: glibc otherwise raises the
     * mmap threshold after the first free and serves later ones from
     * per-thread arenas that never shrink (RSS crept up ~20 MB per round
     * of maximum requests in tests/test_hardening.c).  Setting it fixes
     * the threshold. */
    mallopt(M_MMAP_THRESHOLD, 256 * 1024);
    /* Block the stop signals in every thread; main waits for them. */
    sigset_t set;
    sigemptyset(&set);
    sigaddset(&set, SIGTERM);
    sigaddset(&set, SIGINT);
    pthread_sigmask(SIG_BLOCK, &set, NULL);
    signal(SIGPIPE, SIG_IGN);

    server *s = NULL;
    if (server_start(&cfg, &s) != 0)
        return 1;
    fprintf(stderr, "mecanum-server listening on http://%s:%d/ (%u workers, queue %u)\n", cfg.bind,
            server_port(s), cfg.workers, cfg.queue);
    if (cfg.port_file[0]) {
        FILE *f = fopen(cfg.port_file, "w");
        if (!f || fprintf(f, "%d\n", server_port(s)) < 0 || fclose(f) != 0) {
            fprintf(stderr, "mecanum-server: cannot write %s: %s\n", cfg.port_file, strerror(errno));
            server_stop(s);
            return 1;
        }
    }
    int sig = 0;
    sigwait(&set, &sig);
    fprintf(stderr, "mecanum-server: signal %d, stopping gracefully\n", sig);
    server_stop(s);
    fprintf(stderr, "mecanum-server: stopped\n");
    return 0;
}
