/*
 * compress.h - gzip for HTTP bodies (zlib), and reading Accept-Encoding.
 *
 * Used by static_files.c for the page's assets and by response_gzip.c for
 * the API's JSON/CSV replies: if accepts_gzip(Accept-Encoding) and the
 * body is worth it (GZIP_MIN_BYTES), send gzip_compress()'s output with
 * "Content-Encoding: gzip" and "Vary: Accept-Encoding".  No state, no
 * threads: callable from any thread.
 */
#ifndef MECANUM_COMPRESS_H
#define MECANUM_COMPRESS_H

#include <stddef.h>

/* Below this, gzip's header and the CPU cost more than the bytes saved. */
#define GZIP_MIN_BYTES 1024

/* The level of the API's replies (response_gzip.h, kept job results):
 * 95 % of level 6's saving at a fifth to a sixth of its CPU time on
 * Figure 4 replies (bench/bench_gzip.c, bench/README.md section 9). */
#define GZIP_API_LEVEL 1

/*
 * 1 when an Accept-Encoding value (NULL: header absent) allows gzip:
 * "gzip" or "*" listed with a q-value other than 0 (RFC 9110 12.5.3).
 */
int accepts_gzip(const char *accept_encoding);

/*
 * Compresses n bytes into a gzip stream in bulk memory (*out, *out_len;
 * the caller releases it with bulk_free, model/bulk.h).  The buffer is gzip_out_bound(n) bytes (*out_len of
 * them used).  Returns 0, -ENOMEM, or -EIO for a zlib failure.
 */
int gzip_compress(const void *in, size_t n, int level, char **out, size_t *out_len);

/* The size of gzip_compress's output buffer for n input bytes: zlib's
 * compressBound plus the gzip wrapper, at least deflateBound's figure. */
size_t gzip_out_bound(size_t n);

/* The most memory gzip_compress holds at once for n input bytes: the
 * output buffer and zlib's deflate state (zlib.h: (1 << (windowBits + 2))
 * + (1 << (memLevel + 9)) bytes, 256 KiB at our 15 and 8, plus the
 * stream's own few kB). */
size_t gzip_peak_bytes(size_t n);

#endif
