/*
 * json_parse.h - the one place the API parses JSON text, race-free.
 *
 * Why a wrapper: cJSON 1.7.15 (Debian 12) keeps the last parse error in a
 * static `global_error` (the pointer and offset cJSON_GetErrorPtr reads),
 * and cJSON_ParseWithLengthOpts writes it on EVERY call: it clears it on
 * entry and copies the error into it on failure, whether or not
 * `return_parse_end` is given (checked in the shipped libcjson.so.1.7.15:
 * two stores to the same two words at the function's entry and on its
 * failure path).  Simulations are decoded on MHD's thread and sweeps on the
 * workers, so two parses can run at once: a data race even though we never
 * read the global.  api_json_parse holds one mutex around the parse call;
 * the error offset comes from return_parse_end, never from
 * cJSON_GetErrorPtr.  Nothing else in the API may call cJSON_Parse*.
 *
 * cJSON returns NULL both for bad text and when an allocation fails; the
 * two are told apart by errno, which a failed malloc sets to ENOMEM (POSIX)
 * and which nothing else cJSON calls sets to it (strtod sets only ERANGE).
 *
 * Threads: callable from any thread.  Lock rule: the mutex is a leaf, held
 * only across cJSON_ParseWithLengthOpts (the tree it returns is the
 * caller's; walking and freeing it needs no lock).
 */
#ifndef MECANUM_JSON_PARSE_H
#define MECANUM_JSON_PARSE_H

#include <stddef.h>

#include <cjson/cJSON.h>

#include "api_error.h"

/*
 * Parses `len` bytes (not NUL-terminated; anything) as one JSON value with
 * only whitespace after it.  `what` names the text in messages ("request
 * body").  Returns 0 with *out (free with cJSON_Delete), or -EINVAL with
 * *err filled (400 invalid_json, naming the byte), or -ENOMEM with *err
 * filled (500 internal: out of memory, also inside cJSON).
 */
int api_json_parse(const char *text, size_t len, const char *what, cJSON **out, api_error *err);

#endif
