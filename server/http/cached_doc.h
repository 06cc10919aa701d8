/*
 * cached_doc.h - what the server keeps of a document a client reads on
 * every page load and that changes seldom (openapi.json, the presets): the
 * hash of the last body seen and its gzip'd form, so an unchanged document
 * is compressed once, not per request.  How such a document is answered
 * (ETag, 304, gzip) is endpoints/doc_replies.h.
 *
 * Thread safety: a cached_doc belongs to the server (server_state.h) and is
 * used on MHD's thread only, so it has no lock.
 */
#ifndef MECANUM_CACHED_DOC_H
#define MECANUM_CACHED_DOC_H

#include <stddef.h>
#include <stdint.h>

typedef struct cached_doc {
    int valid;     /* hash, gz and gz_len describe a body seen before */
    uint64_t hash; /* of that body: 64-bit FNV-1a of its bytes */
    char *gz;      /* its gzip'd form (GZIP_API_LEVEL), bulk memory (model/bulk.h);
                    * NULL when it is shorter than GZIP_MIN_BYTES or gzip did not pay */
    size_t gz_len;
} cached_doc;

/* Makes d describe `body` (len bytes): keeps it when the hash is the one
 * seen last, else compresses the body anew.  Returns the hash. */
uint64_t cached_doc_refresh(cached_doc *d, const char *body, size_t len);

/* Frees the kept gzip form; at the server's stop. */
void cached_doc_free(cached_doc *d);

#endif
