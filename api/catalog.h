/*
 * catalog.h - the read-only documents of the API: the model list
 * (GET /api/v1/models) and the ready scenarios (GET /api/v1/presets).
 *
 * Presets are compare requests: the paper's Figures 4/5 (torques (102)),
 * 6 ((103)), 7 ((104)) with the robot (101), and teaching scenarios.  Each
 * one decodes and runs (tests/test_catalog.c).
 */
#ifndef MECANUM_CATALOG_H
#define MECANUM_CATALOG_H

#include <stddef.h>

#include "outbuf.h"

typedef struct api_preset {
    const char *id, *title, *description;
    const char *request; /* JSON text of a compare request */
} api_preset;

extern const api_preset api_presets[];
extern const size_t api_preset_count;

/* Append the documents; return 0 or -ENOMEM. */
int api_write_models(outbuf *b);
int api_write_presets(outbuf *b);

#endif
