/*
 * mecanum-sim - the simulation core on the command line.
 *
 *   mecanum-sim simulate [--csv] [FILE|-]
 *   mecanum-sim compare  [--csv] [FILE|-]
 *
 * Reads one request (docs/api.md, "Request"), prints the response on stdout.
 * Exit status: 0 success; 2 invalid input (error JSON on stderr, naming the
 * field); 1 solver failure or internal error (error JSON on stderr).
 */
#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "../api/characterize_api.h"
#include "../api/handler.h"

#define MAX_INPUT (64u << 20) /* 64 MiB: far above any sensible request */

static void usage(FILE *f)
{
    fputs("usage: mecanum-sim simulate|compare [--csv] [FILE|-]\n"
          "       mecanum-sim characterize [FILE|-]\n"
          "  Reads a JSON request from FILE (or standard input) and prints the\n"
          "  trajectory as JSON, or as CSV with --csv; characterize prints the\n"
          "  feedforward constants kS, kV, kA per model and direction.  See docs/api.md.\n"
          "exit status: 0 ok, 2 invalid input, 1 solver or internal failure\n",
          f);
}

static char *read_all(FILE *f, size_t *len)
{
    size_t cap = 1 << 16, n = 0;
    char *buf = malloc(cap);
    while (buf) {
        size_t got = fread(buf + n, 1, cap - n, f);
        n += got;
        if (got == 0)
            break;
        if (n == cap) {
            if (cap >= MAX_INPUT) {
                free(buf);
                return NULL;
            }
            char *p = realloc(buf, cap * 2);
            if (!p) {
                free(buf);
                return NULL;
            }
            buf = p;
            cap *= 2;
        }
    }
    if (buf && ferror(f)) {
        free(buf);
        return NULL;
    }
    *len = n;
    return buf;
}

int main(int argc, char **argv)
{
    if (argc < 2 || strcmp(argv[1], "--help") == 0 || strcmp(argv[1], "-h") == 0) {
        usage(argc < 2 ? stderr : stdout);
        return argc < 2 ? 2 : 0;
    }
    api_kind kind;
    if (strcmp(argv[1], "simulate") == 0)
        kind = API_SIMULATE;
    else if (strcmp(argv[1], "compare") == 0)
        kind = API_COMPARE;
    else if (strcmp(argv[1], "characterize") == 0)
        kind = API_CHARACTERIZE;
    else {
        usage(stderr);
        return 2;
    }
    api_format format = API_JSON;
    const char *path = "-";
    for (int i = 2; i < argc; i++) {
        if (strcmp(argv[i], "--csv") == 0)
            format = API_CSV;
        else if (argv[i][0] == '-' && argv[i][1] != '\0') {
            usage(stderr);
            return 2;
        } else
            path = argv[i];
    }
    FILE *in = strcmp(path, "-") == 0 ? stdin : fopen(path, "rb");
    if (!in) {
        fprintf(stderr, "{\"error\":{\"code\":\"io\",\"message\":\"cannot open %s: %s\"}}\n", path,
                strerror(errno));
        return 2;
    }
    size_t len = 0;
    char *body = read_all(in, &len);
    if (in != stdin)
        fclose(in);
    if (!body) {
        fputs("{\"error\":{\"code\":\"io\",\"message\":\"cannot read the request\"}}\n", stderr);
        return 2;
    }
    api_limits lim;
    api_limits_default(&lim);
    api_response resp;
    int rc = kind == API_CHARACTERIZE ? api_characterize_handle(body, len, &lim, &resp)
                                      : api_handle(kind, body, len, &lim, format, &resp);
    free(body);
    if (rc != 0) {
        fputs("{\"error\":{\"code\":\"internal\",\"message\":\"out of memory\"}}\n", stderr);
        return 1;
    }
    int status = 0;
    if (resp.status == 200) {
        fwrite(resp.body, 1, resp.len, stdout);
        if (format == API_JSON)
            fputc('\n', stdout);
    } else {
        fwrite(resp.body, 1, resp.len, stderr);
        fputc('\n', stderr);
        /* invalid input is the client's fault (exit 2); a solver failure on
         * valid input, or an internal error, is ours to report (exit 1) */
        int solver = strcmp(resp.code, "solver_failed") == 0 || strcmp(resp.code, "step_limit") == 0 ||
                     strcmp(resp.code, "deadline_exceeded") == 0;
        status = (resp.status >= 500 || solver) ? 1 : 2;
    }
    api_response_free(&resp);
    if (fflush(stdout) != 0)
        return 1;
    return status;
}
