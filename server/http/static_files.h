/*
 * static_files.h - resolving a URL path to a file under the static root.
 *
 * The path MHD hands us is already percent-decoded, so "%2e%2e" arrives as
 * "..".  We refuse any path with a NUL, a backslash or a "." / ".." segment,
 * map a path ending in "/" (the root among them) to that folder's index.html
 * (a folder named without the slash is not a regular file: 404), then
 * resolve symlinks with realpath() and serve only if the result is still
 * inside the root.
 *
 * Caching: every file carries an ETag (its size and modification time in
 * nanoseconds) and a Last-Modified; static_not_modified() answers the
 * conditional headers (a 304 carries no body, and the Content-Length the
 * 200 would have had: static_gzip_size() says which that is).  static_cache_control():
 * HTML revalidates every time ("no-cache"), a versioned URL ("?v=" in the
 * query, as the page names Plotly with its npm version) is immutable for a
 * year, anything else is fresh for 5 minutes and then revalidated.
 *
 * Compression: text files (HTML, JS, CSS, JSON, SVG) of GZIP_MIN_BYTES or
 * more are sent gzip'd (zlib level 9) to clients that accept it.  static_gzip_warm()
 * compresses every such file under the root once, at start, before MHD's
 * thread exists, into a small cache (at most STATIC_GZIP_CACHE_ENTRIES
 * files, STATIC_GZIP_CACHE_BYTES in all; keyed by real path, size and
 * mtime); static_gzip() only looks a file up, so no request compresses on
 * MHD's thread (plotly.min.js took 141-222 ms there, issue 23).  A file
 * edited after start, or one the cache could not hold, is sent plain until
 * the next start.  A reply holds its stream by reference (static_gz), so
 * a thousand readers of plotly share one copy.  The cache has one mutex,
 * held only inside these functions and never together with any other lock.
 */
#ifndef MECANUM_STATIC_FILES_H
#define MECANUM_STATIC_FILES_H

#include <stdatomic.h>
#include <stddef.h>
#include <sys/types.h>

typedef struct static_root {
    char path[4096]; /* realpath of the root */
    size_t len;
} static_root;

/* Returns 0, or -errno if the directory does not exist. */
int static_root_open(static_root *r, const char *dir);

typedef struct static_file {
    int fd;
    off_t size;
    long long mtime;        /* seconds */
    long long mtime_ns;     /* nanoseconds, for the ETag */
    const char *content_type;
    int is_html;
    int compressible;       /* a text type worth gzip */
    char real[4096];        /* resolved path: the gzip cache's key */
    char etag[64];          /* quoted, strong */
    char last_modified[40]; /* IMF-fixdate */
} static_file;

#define STATIC_GZIP_CACHE_ENTRIES 64 /* the page had 33 compressible files and more (issue 24): room to grow */
#define STATIC_GZIP_CACHE_BYTES (32u << 20)

/*
 * Opens the file for url_path. Returns 0 (caller closes f->fd or hands it
 * to MHD), -ENOENT (404), or -EACCES for a path that tries to leave the root
 * (also answered 404, so probing learns nothing).
 */
int static_open(const static_root *r, const char *url_path, static_file *f);

/*
 * 1 when the client's copy is current: If-None-Match lists f's ETag (or
 * "*"), or, without If-None-Match, If-Modified-Since is not older than
 * f's mtime (RFC 9110 13.1.2-13.1.3).  Either header may be NULL.
 */
int static_not_modified(const static_file *f, const char *if_none_match, const char *if_modified_since);

/* 1 when `tag` is one of the comma-separated entity tags in an
 * If-None-Match value `list`, or the list is "*" (weak comparison, RFC 9110
 * 13.1.2). */
int etag_listed(const char *list, const char *tag);

/* The Cache-Control value for f; versioned: the URL carries "?v=". */
const char *static_cache_control(const static_file *f, int versioned);

/*
 * A cached gzip stream, shared by reference: the cache holds one
 * reference and every reply that sends it holds one; the last
 * static_gz_drop frees it (a version replaced by a later static_gzip_warm
 * lives on until its last reply is sent).  data is immutable.  refs is
 * this module's.
 */
typedef struct static_gz {
    atomic_size_t refs;
    size_t len;
    char data[];
} static_gz;

/*
 * The gzip'd content of f from the cache, as a new reference the caller
 * gives back with static_gz_drop (any thread); NULL when this version of f
 * was not compressed at start (send it plain).  Copies nothing.
 */
const static_gz *static_gzip(const static_file *f);
void static_gz_drop(const static_gz *gz);

/* The length of the stream static_gzip() would give, without a reference; 0 or -EAGAIN. */
int static_gzip_size(const static_file *f, size_t *len);

/* At start, single-threaded: compresses every compressible file under r
 * into the cache; returns how many. */
size_t static_gzip_warm(const static_root *r);

#endif
