/*
 * static_files.h - resolving a URL path to a file under the static root.
 *
 * The path MHD hands us is already percent-decoded, so "%2e%2e" arrives as
 * "..".  We refuse any path with a NUL, a backslash or a "." / ".." segment,
 * map "/" and directories to index.html, then resolve symlinks with
 * realpath() and serve only if the result is still inside the root.
 */
#ifndef MECANUM_STATIC_FILES_H
#define MECANUM_STATIC_FILES_H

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
    long long mtime;
    const char *content_type;
    int is_html;
} static_file;

/*
 * Opens the file for url_path. Returns 0 (caller closes f->fd or hands it
 * to MHD), -ENOENT (404), or -EACCES for a path that tries to leave the root
 * (also answered 404, so probing learns nothing).
 */
int static_open(const static_root *r, const char *url_path, static_file *f);

#endif
