/* static_files.c - see static_files.h. */
#define _GNU_SOURCE /* strptime, timegm */
#include "static_files.h"

#include "base/compress.h"
#include "base/lock_order.h"
#include "model/bulk.h"

#include <errno.h>
#include <fcntl.h>
#include <ftw.h>
#include <limits.h>
#include <pthread.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <time.h>
#include <unistd.h>

int static_root_open(static_root *r, const char *dir)
{
    char *p = realpath(dir, NULL);
    if (!p)
        return -errno;
    struct stat st;
    int rc = stat(p, &st) == 0 && S_ISDIR(st.st_mode) ? 0 : -ENOTDIR;
    if (rc == 0 && strlen(p) < sizeof r->path) {
        snprintf(r->path, sizeof r->path, "%s", p);
        r->len = strlen(p);
    } else if (rc == 0) {
        rc = -ENAMETOOLONG;
    }
    free(p);
    return rc;
}

static const char *content_type_of(const char *path, int *is_html, int *compressible)
{
    static const struct {
        const char *ext, *type;
    } types[] = {
        {".html", "text/html; charset=utf-8"},  {".js", "text/javascript; charset=utf-8"},
        {".mjs", "text/javascript; charset=utf-8"}, {".css", "text/css; charset=utf-8"},
        {".json", "application/json"},          {".svg", "image/svg+xml"},
        {".png", "image/png"},                  {".ico", "image/x-icon"},
        {".txt", "text/plain; charset=utf-8"},  {".map", "application/json"},
        {".woff2", "font/woff2"},
    };
    const char *dot = strrchr(path, '.');
    *is_html = 0;
    *compressible = 0;
    for (size_t i = 0; dot && i < sizeof types / sizeof types[0]; i++)
        if (strcmp(dot, types[i].ext) == 0) {
            *is_html = i == 0;
            /* text: html js mjs css json svg txt map; png, ico and woff2 are compressed already */
            *compressible = strncmp(types[i].type, "text/", 5) == 0 || strcmp(types[i].type, "application/json") == 0 ||
                            strcmp(types[i].type, "image/svg+xml") == 0;
            return types[i].type;
        }
    return "application/octet-stream";
}

static int bad_segments(const char *p)
{
    if (strchr(p, '\\'))
        return 1;
    const char *s = p;
    while (*s) {
        while (*s == '/')
            s++;
        const char *e = strchr(s, '/');
        size_t n = e ? (size_t)(e - s) : strlen(s);
        if ((n == 1 && s[0] == '.') || (n == 2 && s[0] == '.' && s[1] == '.'))
            return 1;
        s += n;
    }
    return 0;
}

int static_open(const static_root *r, const char *url_path, static_file *f)
{
    memset(f, 0, sizeof *f);
    f->fd = -1;
    if (url_path[0] != '/' || bad_segments(url_path))
        return -EACCES;
    char joined[PATH_MAX];
    size_t ul = strlen(url_path);
    int n = snprintf(joined, sizeof joined, "%s%s%s", r->path, url_path,
                     url_path[ul - 1] == '/' ? "index.html" : "");
    if (n < 0 || (size_t)n >= sizeof joined)
        return -ENOENT;
    char *real = realpath(joined, NULL);
    if (!real)
        return -ENOENT;
    int rc = 0;
    if (strncmp(real, r->path, r->len) != 0 || (real[r->len] != '/' && real[r->len] != '\0')) {
        rc = -EACCES; /* a symlink out of the root */
        goto cleanup;
    }
    struct stat st;
    int fd = open(real, O_RDONLY | O_CLOEXEC);
    if (fd < 0 || fstat(fd, &st) != 0 || !S_ISREG(st.st_mode)) {
        if (fd >= 0)
            close(fd);
        rc = -ENOENT;
        goto cleanup;
    }
    f->fd = fd;
    f->size = st.st_size;
    f->mtime = (long long)st.st_mtime;
    f->mtime_ns = (long long)st.st_mtim.tv_sec * 1000000000LL + st.st_mtim.tv_nsec;
    f->content_type = content_type_of(real, &f->is_html, &f->compressible);
    f->compressible = f->compressible && f->size >= GZIP_MIN_BYTES;
    snprintf(f->real, sizeof f->real, "%s", real);
    snprintf(f->etag, sizeof f->etag, "\"%llx-%llx\"", (unsigned long long)f->size, (unsigned long long)f->mtime_ns);
    struct tm tmv;
    time_t mt = st.st_mtime;
    if (!gmtime_r(&mt, &tmv) || strftime(f->last_modified, sizeof f->last_modified, "%a, %d %b %Y %H:%M:%S GMT", &tmv) == 0)
        f->last_modified[0] = '\0';
cleanup:
    free(real);
    return rc;
}

/* ---- conditional requests ---- */

int etag_listed(const char *list, const char *tag)
{
    size_t n = strlen(tag);
    for (const char *p = list; *p;) {
        while (*p == ' ' || *p == '\t' || *p == ',')
            p++;
        if (*p == '*')
            return 1;
        if (p[0] == 'W' && p[1] == '/')
            p += 2;
        if (strncmp(p, tag, n) == 0 && (p[n] == '\0' || p[n] == ',' || p[n] == ' ' || p[n] == '\t'))
            return 1;
        const char *c = strchr(p, ',');
        if (!c)
            break;
        p = c;
    }
    return 0;
}

int static_not_modified(const static_file *f, const char *if_none_match, const char *if_modified_since)
{
    if (if_none_match)
        return etag_listed(if_none_match, f->etag);
    if (!if_modified_since)
        return 0;
    struct tm tmv;
    memset(&tmv, 0, sizeof tmv);
    const char *end = strptime(if_modified_since, "%a, %d %b %Y %H:%M:%S GMT", &tmv);
    if (!end || *end)
        return 0; /* not an IMF-fixdate: ignore it, as RFC 9110 says */
    time_t since = timegm(&tmv);
    return since != (time_t)-1 && (long long)since >= f->mtime;
}

const char *static_cache_control(const static_file *f, int versioned)
{
    if (f->is_html)
        return "no-cache";
    return versioned ? "public, max-age=31536000, immutable" : "public, max-age=300";
}

/* ---- the gzip cache ---- */

typedef struct gz_entry {
    char *key; /* real path */
    long long size, mtime_ns;
    static_gz *gz; /* the cache's reference */
    unsigned long long used; /* for least-recently-used eviction */
} gz_entry;

static ms_mutex gz_lock = MS_MUTEX_INITIALIZER(LOCK_LEAF, "static gzip");
static gz_entry gz_cache[STATIC_GZIP_CACHE_ENTRIES];
static size_t gz_bytes; /* the cached streams' bytes */
static unsigned long long gz_clock;

static gz_entry *gz_find(const static_file *f)
{
    for (int i = 0; i < STATIC_GZIP_CACHE_ENTRIES; i++) {
        gz_entry *e = &gz_cache[i];
        if (e->key && strcmp(e->key, f->real) == 0 && e->size == (long long)f->size && e->mtime_ns == f->mtime_ns)
            return e;
    }
    return NULL;
}

void static_gz_drop(const static_gz *gz)
{
    static_gz *g = (static_gz *)gz; /* const for the readers; the count is ours */
    if (g && atomic_fetch_sub_explicit(&g->refs, 1, memory_order_acq_rel) == 1)
        free(g);
}

static void gz_drop(gz_entry *e)
{
    gz_bytes -= e->gz->len;
    free(e->key);
    static_gz_drop(e->gz);
    memset(e, 0, sizeof *e);
}

/* Keeps (key, data) unless it cannot fit; evicts the least recently used. */
static void gz_keep(const static_file *f, const char *data, size_t len)
{
    if (len > STATIC_GZIP_CACHE_BYTES)
        return;
    for (int i = 0; i < STATIC_GZIP_CACHE_ENTRIES; i++) /* an older version of the same file */
        if (gz_cache[i].key && strcmp(gz_cache[i].key, f->real) == 0)
            gz_drop(&gz_cache[i]);
    for (;;) {
        gz_entry *free_slot = NULL, *oldest = NULL;
        for (int i = 0; i < STATIC_GZIP_CACHE_ENTRIES; i++) {
            gz_entry *e = &gz_cache[i];
            if (!e->key && !free_slot)
                free_slot = e;
            if (e->key && (!oldest || e->used < oldest->used))
                oldest = e;
        }
        if (free_slot && gz_bytes + len <= STATIC_GZIP_CACHE_BYTES) {
            char *key = strdup(f->real);
            static_gz *copy = malloc(sizeof *copy + len);
            if (!key || !copy) {
                free(key);
                free(copy);
                return;
            }
            atomic_init(&copy->refs, 1);
            copy->len = len;
            memcpy(copy->data, data, len);
            *free_slot = (gz_entry){key, (long long)f->size, f->mtime_ns, copy, ++gz_clock};
            gz_bytes += len;
            return;
        }
        if (!oldest) /* cannot happen: full or over the bound means something is cached */
            return;
        gz_drop(oldest);
    }
}

static int read_all(int fd, size_t size, char **out)
{
    char *buf = malloc(size ? size : 1);
    if (!buf)
        return -ENOMEM;
    size_t got = 0;
    while (got < size) {
        ssize_t k = pread(fd, buf + got, size - got, (off_t)got);
        if (k < 0 && errno == EINTR)
            continue;
        if (k <= 0) {
            free(buf);
            return -EIO;
        }
        got += (size_t)k;
    }
    *out = buf;
    return 0;
}

/* Static files are compressed once, at start: zlib's best level costs no
 * measurable start time there (the page's 37 files: 60-93 ms at 9 against
 * 69-86 ms at 6, issue 25) and saves 1 kB of Plotly on every first load. */
#define STATIC_GZIP_LEVEL 9

/* Reads and compresses f; 0 with the result in *out, *len. */
static int compress_file(const static_file *f, char **out, size_t *len)
{
    char *plain;
    int rc = read_all(f->fd, (size_t)f->size, &plain);
    if (rc == 0) {
        rc = gzip_compress(plain, (size_t)f->size, STATIC_GZIP_LEVEL, out, len);
        free(plain);
    }
    return rc;
}

const static_gz *static_gzip(const static_file *f)
{
    ms_mutex_lock(&gz_lock);
    gz_entry *e = gz_find(f);
    static_gz *gz = NULL;
    if (e) {
        e->used = ++gz_clock;
        gz = e->gz;
        atomic_fetch_add_explicit(&gz->refs, 1, memory_order_relaxed); /* the cache holds one: never 0 here */
    }
    ms_mutex_unlock(&gz_lock);
    return gz; /* NULL: not compressed at start, sent plain (never compressed here) */
}

int static_gzip_size(const static_file *f, size_t *len)
{
    ms_mutex_lock(&gz_lock);
    gz_entry *e = gz_find(f);
    if (e)
        *len = e->gz->len;
    ms_mutex_unlock(&gz_lock);
    return e ? 0 : -EAGAIN;
}

/* static_gzip_warm's walk (nftw has no user pointer; it runs before any thread) */
static const static_root *warm_root;
static size_t warm_files;

static int warm_one(const char *path, const struct stat *st, int type, struct FTW *ftw)
{
    (void)st;
    (void)ftw;
    if (type != FTW_F || strncmp(path, warm_root->path, warm_root->len) != 0 || path[warm_root->len] != '/')
        return 0;
    static_file f;
    if (static_open(warm_root, path + warm_root->len, &f) != 0)
        return 0;
    char *gz;
    size_t len;
    if (f.compressible && compress_file(&f, &gz, &len) == 0) {
        ms_mutex_lock(&gz_lock);
        gz_keep(&f, gz, len);
        ms_mutex_unlock(&gz_lock);
        bulk_free(gz); /* gzip_compress's output (the cache keeps a copy) */
        warm_files++;
    }
    close(f.fd);
    return 0;
}

size_t static_gzip_warm(const static_root *r)
{
    warm_root = r;
    warm_files = 0;
    (void)nftw(r->path, warm_one, 16, FTW_PHYS);
    return warm_files;
}
