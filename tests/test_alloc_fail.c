/*
 * Allocation failure, SQLite style: fail the Nth allocation, for N = 1, 2, ...
 * until a run completes without reaching N, and check that every failure is
 * reported (a negative return / an error response, never a crash or a
 * success) and that nothing leaks.
 *
 * Two builds of this file (tests/CMakeLists.txt):
 *
 *  test_alloc_fail (every build, ASan included): links test-only copies of
 *    mecanum_model and mecanum_api compiled with -include alloc_redirect.h,
 *    which renames their malloc, calloc, realloc, free (and scandir) to the
 *    alloc_test_* counters below.  cJSON's allocations come through
 *    cJSON_InitHooks.  So exactly our code (api/, model/) and cJSON are
 *    intercepted, whether SUNDIALS is a static or a shared library.  NOT
 *    reached: SUNDIALS (SUNContext_Create, N_VNew_Serial, CVodeCreate, ...
 *    call libc's malloc, and SUNDIALS 6 has no allocator hook) and libc
 *    internals.
 *
 *  test_alloc_fail_all (builds without a sanitizer only, ALLOC_FAIL_INTERPOSE):
 *    the executable defines malloc, calloc, realloc and free itself (glibc's
 *    documented way to replace the allocator, forwarding to __libc_malloc
 *    and friends), so every allocation in the process goes through the
 *    counter, SUNDIALS' included.  Not possible under ASan, whose runtime
 *    owns those symbols.  Each run happens in a forked child, because
 *    SUNDIALS 6 (6.4: Debian's, or scripts/sundials.sh's) itself crashes on
 *    most failed allocations: N_VClone sets result->sunctx without checking
 *    the clone (SUNDIALS 7 checks it), SUNLogger_Create likewise; and
 *    ERKStepCreate leaks what arkInit built when arkInit fails.  A crash is
 *    let pass only when the faulting instruction is SUNDIALS' code and
 *    SUNDIALS is older than 7; a leak only when every leaked block was
 *    allocated from SUNDIALS' code.
 *    Anything else, in our code, fails the test.  SUNDIALS' code is: a
 *    shared SUNDIALS, the libsundials_* objects (dladdr); the static build of
 *    scripts/sundials.sh, section sundials_text, into which the test's copies
 *    of its archives move their .text (tests/CMakeLists.txt), between the
 *    linker's __start_/__stop_sundials_text.  A crash inside libc counts as
 *    SUNDIALS' when libc's innermost caller is (SUNLogger_Destroy fcloses an
 *    uninitialised FILE once SUNLogger_Create failed).  main() first checks
 *    that CVodeCreate is classed as SUNDIALS' and sim_run, api_handle as ours.
 *    ALLOC_FAIL_DEBUG="<case name>:<N>" runs one case in-process (for gdb)
 *    and lists the blocks it left with their allocating function.
 *
 * Leaks: the wrappers keep a count of live blocks; after each run is cleaned
 * up the count must be back where it started.  In the ASan build,
 * LeakSanitizer checks the same at exit.
 *
 * Two modes: ONCE fails only the Nth allocation (the code goes on and later
 * allocations succeed: recovery paths); FROM_N fails the Nth and every later
 * one (cleanup paths that themselves allocate).
 */
#ifdef ALLOC_FAIL_INTERPOSE
#define _GNU_SOURCE /* dladdr, REG_RIP */
#endif
#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <cjson/cJSON.h>
#include <sundials/sundials_config.h>
#ifdef ALLOC_FAIL_INTERPOSE
#include <cvode/cvode.h>
#include <dlfcn.h>
#include <execinfo.h>
#include <signal.h>
#include <sys/mman.h>
#include <ucontext.h>
#include <sys/wait.h>
#include <unistd.h>
#endif

#include "check.h"
#include "handler.h"
#include "request.h"
#include "response.h"

#ifdef ALLOC_FAIL_INTERPOSE
void *__libc_malloc(size_t n);
void *__libc_calloc(size_t k, size_t n);
void *__libc_realloc(void *p, size_t n);
void __libc_free(void *p);
#define REAL(fn) __libc_##fn
#define FAILING(fn) fn
#else /* our code calls these instead of libc's: tests/alloc_redirect.h */
#include <dirent.h>
#define REAL(fn) fn
#define FAILING(fn) alloc_test_##fn
int alloc_test_scandir(const char *dir, struct dirent ***names,
                       int (*keep)(const struct dirent *),
                       int (*order)(const struct dirent **, const struct dirent **));
#endif
void *FAILING(malloc)(size_t n);
void *FAILING(calloc)(size_t k, size_t n);
void *FAILING(realloc)(void *p, size_t n);
void FAILING(free)(void *p);

typedef enum { ONCE, FROM_N } fail_mode;

static long alloc_calls;   /* allocations seen since arm() */
static long fail_at;       /* 1-based call to fail; 0 = none */
static fail_mode mode;
static long injected;      /* failures handed out since arm() */
static long live_blocks;   /* successful allocations not yet freed */

static int should_fail(void)
{
    long k = ++alloc_calls;
    int fail = fail_at > 0 && (mode == ONCE ? k == fail_at : k >= fail_at);
    if (fail)
        injected++;
    return fail;
}

#ifdef ALLOC_FAIL_INTERPOSE
#ifdef ALLOC_FAIL_SUNDIALS_SECTION
/* Static SUNDIALS: its archives' code is in section sundials_text, whose
 * bounds the linker defines (tests/CMakeLists.txt). */
extern const char __start_sundials_text[], __stop_sundials_text[];
#endif

/* Whether the code at `pc` is SUNDIALS' (async-signal-safe when static). */
static int in_sundials_code(const void *pc)
{
#ifdef ALLOC_FAIL_SUNDIALS_SECTION
    const char *p = pc;
    return p >= __start_sundials_text && p < __stop_sundials_text;
#else /* shared: by the file name of the library holding it */
    Dl_info info;
    if (!dladdr(pc, &info) || !info.dli_fname)
        return 0;
    const char *base = strrchr(info.dli_fname, '/');
    return strncmp(base ? base + 1 : info.dli_fname, "libsundials_", 12) == 0;
#endif
}
#endif

/* While tracking (one run): who allocated each block still live, so a leak
 * can be pinned on its allocating library.  Appended, scanned linearly. */
enum { TRACK_MAX = 4096 };
static struct {
    void *p, *caller;
} tracked[TRACK_MAX];
static int tracking, tracked_n;

static void track(void *p, void *caller)
{
    if (tracking && p && tracked_n < TRACK_MAX)
        tracked[tracked_n].p = p, tracked[tracked_n++].caller = caller;
}

static void untrack(void *p)
{
    for (int i = 0; tracking && p && i < tracked_n; i++)
        if (tracked[i].p == p) {
            tracked[i].p = NULL;
            return;
        }
}

/* Blocks still live from the tracked run: prints each (verbose) and returns
 * how many were allocated outside SUNDIALS' libraries. */
static long untracked_leaks(int verbose)
{
    long ours = 0;
    for (int i = 0; i < tracked_n; i++) {
        if (!tracked[i].p)
            continue;
        const char *obj = "?", *sym = "?";
#ifdef ALLOC_FAIL_INTERPOSE
        Dl_info info;
        if (dladdr(tracked[i].caller, &info)) {
            obj = info.dli_fname ? info.dli_fname : "?";
            sym = info.dli_sname ? info.dli_sname : "?";
        }
#endif
#ifdef ALLOC_FAIL_INTERPOSE
        ours += !in_sundials_code(tracked[i].caller);
#else
        ours++;
#endif
        if (verbose)
            fprintf(stderr, "    still live: %p from %s (%s)\n", tracked[i].p, sym, obj);
    }
    tracking = 0, tracked_n = 0;
    return ours;
}

void *FAILING(malloc)(size_t n)
{
    if (should_fail()) {
        errno = ENOMEM; /* like a real failure (POSIX) */
        return NULL;
    }
    void *p = REAL(malloc)(n);
    if (p)
        live_blocks++;
    track(p, __builtin_return_address(0));
    return p;
}

void *FAILING(calloc)(size_t k, size_t n)
{
    if (should_fail()) {
        errno = ENOMEM;
        return NULL;
    }
    void *p = REAL(calloc)(k, n);
    if (p)
        live_blocks++;
    track(p, __builtin_return_address(0));
    return p;
}

void *FAILING(realloc)(void *old, size_t n)
{
    if (should_fail()) {
        errno = ENOMEM;
        return NULL; /* like a real failure: old stays valid */
    }
    void *p = REAL(realloc)(old, n);
    if (p) {
        untrack(old);
        track(p, __builtin_return_address(0));
    }
    if (p && !old)
        live_blocks++;
    else if (!p && old && n == 0)
        live_blocks--; /* glibc's realloc(p, 0) frees p */
    return p;
}

void FAILING(free)(void *p)
{
    if (p)
        live_blocks--;
    untrack(p);
    REAL(free)(p);
}

#ifndef ALLOC_FAIL_INTERPOSE
/* scandir allocates the array and each entry with libc's malloc, and our
 * code frees them with (our) free: one allocation that may fail, n + 1 blocks. */
int alloc_test_scandir(const char *dir, struct dirent ***names,
                       int (*keep)(const struct dirent *),
                       int (*order)(const struct dirent **, const struct dirent **))
{
    if (should_fail()) {
        errno = ENOMEM;
        return -1;
    }
    int n = scandir(dir, names, keep, order);
    if (n >= 0)
        live_blocks += n + 1;
    return n;
}
#endif

static void arm(long n, fail_mode m)
{
    alloc_calls = 0, injected = 0, fail_at = n, mode = m;
}

static void disarm(void)
{
    fail_at = 0;
}

/* A compare request that allocates in every decoder branch it can: knots. */
static const char compare_body[] =
    "{\"models\": [\"exact\", \"approximate\", \"approximate_nonholonomic\"],"
    " \"robot\": {\"m0\": 3.1, \"rho\": 0.15},"
    " \"torques\": {\"type\": \"piecewise_linear\", \"t\": [0, 0.5, 1.2],"
    "  \"values\": [[0.05, 0.25, -0.05, 0.2], [0.1, 0.0, 0.1, 0.0], [0, 0, 0, 0]]},"
    " \"initial\": {\"omega\": 0.2}, \"t_end\": 1.5, \"samples\": 31,"
    " \"solver\": {\"rtol\": 1e-6}}";

static const char simulate_body[] =
    "{\"model\": \"exact\", \"torques\": {\"type\": \"sine\", \"amplitude\": [0.1, 0.1, 0.1, 0.1],"
    " \"frequency\": [1, 1, 1, 1]}, \"t_end\": 1, \"samples\": 11}";

/* One run of the code under test: it calls disarm() right after the call
 * that may fail, checks the outcome (injected tells whether a failure was
 * handed out) and cleans up. */
typedef void (*alloc_step)(void *ctx);

/* What one run with allocation N failing came to. */
typedef struct outcome {
    int injected; /* a failure was handed out */
    int crashed;  /* the signal that killed it (fork mode), else 0 */
    int in_sundials; /* it crashed inside a SUNDIALS library */
} outcome;

#ifdef ALLOC_FAIL_INTERPOSE
/*
 * Failures inside SUNDIALS can crash SUNDIALS itself (see the top of the
 * file), so each run happens in a child process.  A child killed by a signal
 * writes whether the faulting instruction is SUNDIALS' code, and the object
 * holding it, into a page it shares with the parent; only a crash inside
 * SUNDIALS 6 is let pass.
 */
static const char *libc_object; /* file name of the library holding fclose */

static int in_libc(const void *pc)
{
    Dl_info info;
    return dladdr(pc, &info) && info.dli_fname && strcmp(info.dli_fname, libc_object) == 0;
}

/* Whose crash it is when the faulting instruction is libc's (SUNDIALS 6's
 * SUNLogger_Destroy fcloses an uninitialised FILE after SUNLogger_Create
 * failed): that of the innermost caller outside libc and this handler. */
static int libc_called_from_sundials(void)
{
    void *frames[32];
    const int n = backtrace(frames, 32);
    int i = 1; /* frames[0] is on_crash */
    while (i < n && in_libc(frames[i]))
        i++;
    /* a return address: the call instruction is just before it */
    return i < n && in_sundials_code((const char *)frames[i] - 1);
}

typedef struct fault_report {
    int in_sundials;  /* the faulting instruction is SUNDIALS' code */
    char object[248]; /* the shared object (or executable) holding it */
} fault_report;
static fault_report *fault; /* shared with the child */

static void on_crash(int sig, siginfo_t *si, void *uc_)
{
    (void)si;
    const char *obj = "unknown";
#if defined(__x86_64__)
    const ucontext_t *uc = uc_;
    const void *pc = (const void *)uc->uc_mcontext.gregs[REG_RIP];
    Dl_info info;
    if (dladdr(pc, &info) && info.dli_fname)
        obj = info.dli_fname;
    fault->in_sundials = in_sundials_code(pc) || (in_libc(pc) && libc_called_from_sundials());
#else
    (void)uc_;
#endif
    snprintf(fault->object, sizeof fault->object, "%s", obj);
    signal(sig, SIG_DFL);
    raise(sig);
}

static outcome run_one(const char *name, alloc_step step, void *ctx, long n, fail_mode m,
                       long base)
{
    outcome o = {0, 0, 0};
    memset(fault, 0, sizeof *fault);
    fflush(NULL);
    pid_t pid = fork();
    if (pid == 0) {
        struct sigaction sa = {.sa_sigaction = on_crash, .sa_flags = SA_SIGINFO};
        sigaction(SIGSEGV, &sa, NULL);
        sigaction(SIGBUS, &sa, NULL);
        const int checks_failed_before = check_failed; /* the parent's, copied */
        tracking = 1;
        arm(n, m);
        step(ctx);
        disarm();
        tracking = 0;
        /* SUNDIALS 6's own failure paths leak (ERKStepCreate after arkInit
         * fails frees nothing it built); blocks WE allocated must not. */
        const long live = live_blocks - base, ours = untracked_leaks(0);
        if (live)
            fprintf(stderr, "%s: N = %ld leaves %ld block(s), %ld of them allocated outside SUNDIALS\n",
                    name, n, live, ours);
        const int leaked = SUNDIALS_VERSION_MAJOR < 7 ? ours != 0 : live != 0;
        _exit((injected ? 1 : 0) | (check_failed > checks_failed_before || leaked ? 2 : 0));
    }
    int st = 0;
    if (pid < 0 || waitpid(pid, &st, 0) != pid) {
        perror("fork/waitpid");
        exit(1);
    }
    if (WIFSIGNALED(st)) {
        o.crashed = WTERMSIG(st);
        o.injected = 1;
        o.in_sundials = fault->in_sundials;
        printf("    N = %ld: killed by signal %d in %s%s\n", n, o.crashed, fault->object,
               o.in_sundials ? ", attributed to SUNDIALS" : "");
        return o;
    }
    o.injected = WEXITSTATUS(st) & 1;
    CHECK((WEXITSTATUS(st) & 2) == 0); /* the child's checks and leak count */
    return o;
}
#else
static outcome run_one(const char *name, alloc_step step, void *ctx, long n, fail_mode m,
                       long base)
{
    outcome o = {0, 0, 0};
    arm(n, m);
    step(ctx);
    disarm();
    o.injected = injected != 0;
    if (live_blocks != base) {
        fprintf(stderr, "%s: N = %ld leaks %ld block(s)\n", name, n, live_blocks - base);
        CHECK(live_blocks == base);
        live_blocks = base; /* report each N once */
    }
    return o;
}
#endif

/* Runs `step` with the Nth allocation failing, N = 1, 2, ..., until a run
 * sees no injected failure; after every run the live-block count must be
 * back at its starting value. */
static void for_each_n(const char *name, fail_mode m, alloc_step step, void *ctx)
{
    const long base = live_blocks;
    long n = 1, failed_runs = 0, crashes = 0;
    /* ALLOC_FAIL_DEBUG="<name>:<N>" runs that one case in-process, for gdb */
    const char *dbg = getenv("ALLOC_FAIL_DEBUG");
    if (dbg && strncmp(dbg, name, strlen(name)) == 0 && dbg[strlen(name)] == ':') {
        tracking = 1;
        arm(atol(dbg + strlen(name) + 1), m);
        step(ctx);
        disarm();
        tracking = 0;
        untracked_leaks(1);
        exit(check_summary(name));
    }
    for (;; n++) {
        outcome o = run_one(name, step, ctx, n, m, base);
        if (o.crashed) {
            /* SUNDIALS 6 dereferences unchecked allocations (N_VClone,
             * SUNLogger_Create); 7 checks them.  Anything else is ours. */
            CHECK(o.in_sundials && SUNDIALS_VERSION_MAJOR < 7);
            crashes++;
        }
        if (!o.injected)
            break;
        failed_runs++;
    }
    CHECK(failed_runs > 0); /* the loop did reach an allocation */
    printf("  %-38s N = 1..%ld: %ld runs failed an allocation", name, n, failed_runs);
    printf(crashes ? ", %ld of them crashed in SUNDIALS\n" : "\n", crashes);
}

/* After a step's call: what must hold if an allocation failed, else. */
#define EXPECT(if_failed, if_not)                                                            \
    do {                                                                                     \
        if (injected)                                                                        \
            CHECK(if_failed);                                                                \
        else                                                                                 \
            CHECK(if_not);                                                                   \
    } while (0)

typedef struct decode_ctx {
    const char *body;
    api_kind kind;
    api_limits lim;
    long status_400, status_500; /* how the failures were reported */
} decode_ctx;

static void decode_step(void *p)
{
    decode_ctx *c = p;
    api_request req;
    api_error err;
    memset(&err, 0, sizeof err);
    int rc = api_request_decode(c->body, strlen(c->body), c->kind, &c->lim, &req, &err);
    disarm();
    if (injected) { /* an allocation failure is the server's: 500, never 400 invalid_json */
        CHECK(rc < 0 && err.status == 500 && err.message[0]);
        c->status_400 += err.status == 400;
        c->status_500 += err.status == 500;
    } else {
        CHECK(rc == 0);
    }
    api_request_free(&req);
}

typedef struct sim_ctx {
    const sim_request *req;
    dyn_model model;
} sim_ctx;

static void sim_step(void *p)
{
    sim_ctx *c = p;
    sim_result res;
    sim_error se;
    int rc = sim_run(c->req, c->model, &res, &se);
    disarm();
    EXPECT(rc < 0 && se.message[0] && res.data == NULL, rc == 0 && res.data != NULL);
    sim_result_free(&res);
}

typedef struct encode_ctx {
    const api_request *req;
    const sim_result *results;
    api_format format;
} encode_ctx;

static void encode_step(void *p)
{
    encode_ctx *c = p;
    api_response out;
    memset(&out, 0, sizeof out);
    int rc = api_encode(c->req, c->results, c->format, &out);
    disarm();
    EXPECT(rc < 0 && out.body == NULL, rc == 0 && out.body != NULL && out.len > 0);
    api_response_free(&out);
}

typedef struct handle_ctx {
    api_limits lim;
    long error_bodies, no_body;
} handle_ctx;

/* The whole path the server takes: decode, run, encode, or an error body. */
static void handle_step(void *p)
{
    handle_ctx *c = p;
    api_response out;
    int rc = api_handle(API_COMPARE, compare_body, strlen(compare_body), &c->lim, API_JSON, &out);
    disarm();
    if (!injected) {
        CHECK(rc == 0 && out.status == 200 && out.body);
    } else if (rc == 0) { /* the failure became an error response ... */
        CHECK(out.status >= 400 && out.body && strstr(out.body, "\"error\""));
        c->error_bodies++;
    } else { /* ... or not even that could be allocated: no body, an error code */
        CHECK(rc < 0 && out.body == NULL);
        c->no_body++;
    }
    api_response_free(&out);
}

static void run_mode(fail_mode m)
{
    api_limits lim;
    api_limits_default(&lim);
    decode_ctx dc[] = {{compare_body, API_COMPARE, lim, 0, 0}, {simulate_body, API_SIMULATE, lim, 0, 0}};
    for_each_n("decode compare", m, decode_step, &dc[0]);
    for_each_n("decode simulate", m, decode_step, &dc[1]);
#ifndef ALLOC_FAIL_INTERPOSE /* (counted in the children otherwise) */
    for (int k = 0; k < 2; k++)
        printf("  %-38s reported as 400 invalid_json %ld times, as 500 %ld times\n", "",
               dc[k].status_400, dc[k].status_500);
#endif

    api_request req[2];
    api_error err;
    sim_result results[2][DYN_MODEL_COUNT];
    memset(results, 0, sizeof results);
    for (int k = 0; k < 2; k++) {
        CHECK(api_request_decode(dc[k].body, strlen(dc[k].body), dc[k].kind, &lim, &req[k], &err) == 0);
        CHECK(api_run_all(&req[k], results[k], &err) == 0);
    }

    static const char *const methods[] = {"adams", "bdf", "erk"};
    sim_request sreq = req[0].sim; /* shares the knots; not freed separately */
    for (int meth = SIM_ADAMS; meth <= SIM_ERK; meth++) {
        sreq.solver.method = (sim_method)meth;
        for (int model = 0; model < DYN_MODEL_COUNT; model++) {
            char name[64];
            snprintf(name, sizeof name, "sim_run %s %s", dyn_model_name((dyn_model)model),
                     methods[meth]);
            sim_ctx sc = {&sreq, (dyn_model)model};
            for_each_n(name, m, sim_step, &sc);
        }
    }

    for (int k = 0; k < 2; k++)
        for (int format = API_JSON; format <= API_CSV; format++) {
            char name[64];
            snprintf(name, sizeof name, "encode %s %s", k == 0 ? "compare" : "simulate",
                     format == API_CSV ? "csv" : "json");
            encode_ctx ec = {&req[k], results[k], (api_format)format};
            for_each_n(name, m, encode_step, &ec);
        }

    handle_ctx hc = {lim, 0, 0};
    for_each_n("api_handle compare json", m, handle_step, &hc);
#ifndef ALLOC_FAIL_INTERPOSE
    printf("  %-38s %ld error responses, %ld runs without memory for one\n", "", hc.error_bodies,
           hc.no_body);
#endif

    for (int k = 0; k < 2; k++) {
        api_results_free(results[k], req[k].model_count);
        api_request_free(&req[k]);
    }
}

int main(void)
{
    /* redundant when interposing (cJSON's malloc is ours then), needed with --wrap */
    cJSON_Hooks hooks = {.malloc_fn = FAILING(malloc), .free_fn = FAILING(free)};
    cJSON_InitHooks(&hooks);
#ifdef ALLOC_FAIL_INTERPOSE
    Dl_info libc_info;
    if (!dladdr((const void *)fclose, &libc_info) || !libc_info.dli_fname) {
        fprintf(stderr, "dladdr(fclose) failed\n");
        return 1;
    }
    libc_object = libc_info.dli_fname;
    void *preload[1];
    (void)backtrace(preload, 1); /* loads libgcc_s now, not in a signal handler */
    /* the attribution must tell SUNDIALS' code from ours, or it hides bugs */
    CHECK(in_sundials_code((const void *)CVodeCreate));
    CHECK(!in_sundials_code((const void *)sim_run) && !in_sundials_code((const void *)api_handle));
    fault = mmap(NULL, sizeof *fault, PROT_READ | PROT_WRITE, MAP_SHARED | MAP_ANONYMOUS, -1, 0);
    if (fault == MAP_FAILED) {
        perror("mmap");
        return 1;
    }
#endif
    printf("mode ONCE: only the Nth allocation fails\n");
    run_mode(ONCE);
    printf("mode FROM_N: the Nth and every later allocation fail\n");
    run_mode(FROM_N);
    return check_summary("test_alloc_fail");
}
