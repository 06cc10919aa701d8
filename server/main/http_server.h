/*
 * http_server.h - the server's lifecycle: start (wiring the layers: pool,
 * budget, sweep engine, job store, connection guard, libmicrohttpd) and
 * the graceful stop.  The design (threads, lock order, ownership, the
 * numbered shutdown steps server_stop follows) is server/README.md.
 */
#ifndef MECANUM_HTTP_SERVER_H
#define MECANUM_HTTP_SERVER_H

#include "http/config.h"

typedef struct server server;

/* Starts listening and serving. Returns 0 or a negative errno; on failure
 * *out is NULL and a reason was printed to stderr. */
int server_start(const server_config *cfg, server **out);

/* The bound TCP port (useful with port 0). */
int server_port(const server *s);

/* Graceful stop (server/README.md, "Shutdown"), then frees *s. Accepts NULL. */
void server_stop(server *s);

#endif
