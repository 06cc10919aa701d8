/* static_files.c - see static_files.h. */
#include "static_files.h"

#include <errno.h>
#include <fcntl.h>
#include <limits.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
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

static const char *content_type_of(const char *path, int *is_html)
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
    for (size_t i = 0; dot && i < sizeof types / sizeof types[0]; i++)
        if (strcmp(dot, types[i].ext) == 0) {
            *is_html = i == 0;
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
    f->content_type = content_type_of(real, &f->is_html);
cleanup:
    free(real);
    return rc;
}
