/*
 * get_endpoints.h - the GET/HEAD endpoints answered at once on MHD's thread:
 * the catalog (models, presets), the OpenAPI document, health, readiness,
 * limits, metrics, and the page's static files.
 */
#ifndef MECANUM_GET_ENDPOINTS_H
#define MECANUM_GET_ENDPOINTS_H

#include "http/server_state.h"

/* The endpoint `ep` (one of the ROUTE_GET routes of routes.c). */
enum MHD_Result serve_get(request_state *rs, metrics_endpoint ep);

/* A file under the static root for `url`, or 404. */
enum MHD_Result serve_static(request_state *rs, const char *url);

#endif
