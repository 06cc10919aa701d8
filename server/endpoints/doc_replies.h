/*
 * doc_replies.h - the GET replies of openapi.json and the presets, which
 * the page reads on every load: cacheable and gzip'd instead of no-store
 * (issue 26).
 *
 *  - ETag: strong, the body's hash (http/cached_doc.h), with "-gz"
 *    appended for the gzip'd form (RFC 9110 8.8.3: an encoding is its own
 *    representation);
 *  - Cache-Control: no-cache: a client keeps its copy and revalidates it
 *    at each use, so a presets folder edited under a running server, or a
 *    new server version, is seen at once;
 *  - If-None-Match listing either tag (or "*"): 304 with the tag and the
 *    Content-Length of the representation the 200 would have been
 *    (reply_not_modified, http/replies.h);
 *  - gzip when the client accepts it and the kept gzip form exists.
 *
 * On MHD's thread (the cached_doc is used without a lock).
 */
#ifndef MECANUM_DOC_REPLIES_H
#define MECANUM_DOC_REPLIES_H

#include "http/server_state.h"

/* Answers rs (GET or HEAD) with `body` (emptied) of Content-Type `type`,
 * 200 or 304, keeping what it learns in d. */
enum MHD_Result serve_cached_doc(request_state *rs, cached_doc *d, outbuf *body, const char *type);

#endif
