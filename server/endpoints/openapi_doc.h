/* openapi_doc.h - api/openapi.json, embedded at build time (embed.cmake). */
#ifndef MECANUM_OPENAPI_DOC_H
#define MECANUM_OPENAPI_DOC_H
#include <stddef.h>
extern const char openapi_json[];
extern const size_t openapi_json_len;
#endif
