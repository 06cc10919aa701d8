/*
 * probe.h - `mecanum-server --probe`: GET /healthz on 127.0.0.1:PORT and
 * exit 0 if it answers 200 within two seconds, 1 otherwise.  For container
 * health checks, so the runtime image needs no curl.
 */
#ifndef MECANUM_PROBE_H
#define MECANUM_PROBE_H

int probe_health(int port);

#endif
