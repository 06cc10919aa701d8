/*
 * test_output.c - the request's `output` (api/output.h, docs/api.md
 * "Output"): series selection, divergence arrays, significant digits, in
 * JSON and CSV, and its refusals.
 *
 * Expected values never come from the code under test: digits are checked
 * against the C library's exact conversion (printf "%.*e" is correctly
 * rounded in glibc) and against the full-precision reply's own numbers;
 * units against the documented table (docs/api.md); the default reply
 * against itself with no `output`, with an empty one and with every name
 * listed.
 */
#include <errno.h>
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <cjson/cJSON.h>

#include "bulk.h"
#include "check.h"
#include "dtoa.h"
#include "handler.h"
#include "response.h"
#include "sweep.h"

/* ---- dtoa_digits against the oracle ---------------------------------- */

/* Significant digits of a number's text: leading zeros and, for a text
 * without a point, trailing zeros ("1000" is one digit) do not count. */
static int significant_digits(const char *s, size_t len)
{
    char d[64];
    int n = 0, point = 0;
    for (size_t i = 0; i < len && s[i] != 'e' && n < 63; i++) {
        if (s[i] == '.')
            point = 1;
        else if (s[i] >= '0' && s[i] <= '9' && (n > 0 || s[i] != '0'))
            d[n++] = s[i];
    }
    while (!point && n > 1 && d[n - 1] == '0')
        n--;
    return n;
}

/* One double at every digit count: the text has at most d digits and
 * reads back to the oracle's d-digit rounding, or (when v's shortest text
 * has at most d digits, which dtoa_digits then keeps) to v itself. */
static void check_digits_one(double v, long *wrong)
{
    for (int d = 1; d <= 17; d++) {
        char mine[DTOA_BUFSIZE + 1], oracle[64];
        const int len = dtoa_digits(mine, v, d);
        mine[len] = '\0';
        snprintf(oracle, sizeof oracle, "%.*e", d - 1, v);
        const double back = strtod(mine, NULL);
        const int ok = len <= dtoa_maxlen(d) && significant_digits(mine, (size_t)len) <= d &&
                       (back == strtod(oracle, NULL) || back == v);
        if (!ok && (*wrong)++ < 10)
            fprintf(stderr, "dtoa_digits(%.17g, %d) = %s, oracle %s\n", v, d, mine, oracle);
    }
}

static double from_bits(uint64_t b)
{
    double v;
    memcpy(&v, &b, sizeof v);
    return v;
}

static void digits_against_oracle(void)
{
    long wrong = 0, checked = 0;
    static const double edges[] = {0.0, -0.0, 1.0, 0.5, 0.125, 0.95, 9.5, 99.5, 999999.5, 0.1, 1e16,
                                   1e15, 9.999999e15, 5e-324, 1.7976931348623157e308, 2.5e-5,
                                   9007199254740993.0, 0.30000000000000004};
    for (size_t i = 0; i < sizeof edges / sizeof edges[0]; i++, checked++)
        check_digits_one(edges[i], &wrong), check_digits_one(-edges[i], &wrong);
    for (int i = 0; i < 100000; i++, checked += 2) {
        const uint64_t hi = (uint64_t)(check_uniform(0, 4294967296.0)), lo = (uint64_t)(check_uniform(0, 4294967296.0));
        const double v = from_bits((hi << 32 | lo) & 0x7FEFFFFFFFFFFFFFull);
        check_digits_one(v, &wrong);
        check_digits_one(check_uniform(-1e3, 1e3) * pow(10, check_uniform(-8, 6)), &wrong);
    }
    /* ties in the shortest text: k + 5 at the next place (d + 1 digits
     * ending in 5), whose exact binary value lies on either side */
    for (int i = 0; i < 20000; i++, checked++) {
        char text[32];
        const int d = 1 + i % 15;
        const double k = floor(check_uniform(pow(10, d - 1), pow(10, d)));
        snprintf(text, sizeof text, "%.0f5e%d", k, (int)check_uniform(-12, 12));
        check_digits_one(strtod(text, NULL), &wrong);
    }
    printf("dtoa_digits: %ld doubles x 17 digit counts against printf, %ld wrong\n", checked, wrong);
    CHECK(wrong == 0);
}

/* ---- replies ------------------------------------------------------------ */

#define FIG4 "\"torques\":{\"type\":\"constant\",\"values\":[0.05,0.25,-0.05,0.2]},\"t_end\":4,\"samples\":201"
#define MOTOR                                                                                              \
    "\"drive\":{\"motor\":{\"nominal_voltage\":12,\"stall_torque\":2.425,\"stall_current\":133,"          \
    "\"free_current\":2.7,\"free_speed\":556.06,\"gear_ratio\":10.71},"                                 \
    "\"voltage\":{\"type\":\"constant\",\"values\":[6,6,6,6]}},\"friction\":{\"mu\":0.8},\"t_end\":1,\"samples\":101"
#define THREE "\"models\":[\"exact\",\"approximate\",\"approximate_nonholonomic\"],"

typedef struct reply {
    int status;
    char *body;
    size_t len;
    cJSON *json;
} reply;

static reply run(api_kind kind, api_format format, const char *body)
{
    api_limits lim;
    api_limits_default(&lim);
    api_response out;
    reply r = {0};
    if (api_handle(kind, body, strlen(body), &lim, format, &out) != 0)
        return r;
    r.status = out.status;
    r.len = out.len;
    r.body = malloc(out.len + 1);
    memcpy(r.body, out.body, out.len + 1);
    api_response_free(&out);
    /* wall_time_s is the one number that differs between two runs: 0 here */
    for (char *w = r.body; (w = strstr(w, "\"wall_time_s\":")) != NULL;) {
        w += 14;
        const size_t digits = strcspn(w, ",}");
        *w = '0';
        memmove(w + 1, w + digits, strlen(w + digits) + 1);
    }
    r.len = strlen(r.body);
    if (format == API_JSON)
        r.json = cJSON_Parse(r.body);
    return r;
}

static void reply_free(reply *r)
{
    free(r->body);
    cJSON_Delete(r->json);
}

static const cJSON *at(const cJSON *o, const char *a, const char *b, const char *c)
{
    const cJSON *x = cJSON_GetObjectItemCaseSensitive(o, a);
    if (b)
        x = cJSON_GetObjectItemCaseSensitive(x, b);
    if (c)
        x = cJSON_GetObjectItemCaseSensitive(x, c);
    return x;
}

/* The reply's field name on error, "" if none. */
static const char *error_field(const reply *r)
{
    const cJSON *f = at(r->json, "error", "field", NULL);
    return cJSON_IsString(f) ? f->valuestring : "";
}

/* No output, an empty one, and one listing every series the full reply has
 * (in reverse) with divergence true: the same bytes, JSON and CSV. */
static void default_unchanged(api_kind kind, const char *fields)
{
    char body[2048];
    snprintf(body, sizeof body, "{%s}", fields);
    reply full = run(kind, API_JSON, body);
    CHECK(full.status == 200 && full.json);
    const cJSON *runs = kind == API_COMPARE ? at(full.json, "runs", NULL, NULL) : NULL;
    const cJSON *widest = kind == API_COMPARE ? at(runs, "exact", "units", NULL) : at(full.json, "units", NULL, NULL);
    char names[1024] = "";
    int count = cJSON_GetArraySize(widest);
    for (int i = count - 1; i >= 0; i--) {
        strcat(names, i < count - 1 ? ",\"" : "\"");
        strcat(names, cJSON_GetArrayItem(widest, i)->string);
        strcat(names, "\"");
    }
    static const char *const variants[] = {"", "\"series\":[", "\"divergence\":true,\"series\":["};
    for (int f = 0; f < 2; f++) {
        reply base = run(kind, f ? API_CSV : API_JSON, body);
        for (int v = 0; v < 3; v++) {
            if (v == 2 && kind == API_SIMULATE)
                continue;
            char with[4096];
            snprintf(with, sizeof with, "{%s,\"output\":{%s%s%s}}", fields, variants[v], v ? names : "", v ? "]" : "");
            reply r = run(kind, f ? API_CSV : API_JSON, with);
            const int same = r.status == 200 && r.len == base.len && memcmp(r.body, base.body, base.len) == 0;
            CHECK(same);
            if (!same)
                fprintf(stderr, "variant %d, format %d: %d %.300s\n", v, f, r.status, r.body);
            reply_free(&r);
        }
        reply_free(&base);
    }
    reply_free(&full);
}

/* Documented units (docs/api.md, "Response") of the series selected below. */
static const char *documented_unit(const char *name)
{
    static const char *const table[][2] = {{"t", "s"}, {"x", "m"}, {"psi", "rad"}, {"F1", "N"},
                                          {"mu_required1", "1"}, {"V1", "V"}, {"I2", "A"}};
    for (size_t i = 0; i < sizeof table / sizeof table[0]; i++)
        if (strcmp(table[i][0], name) == 0)
            return table[i][1];
    return NULL;
}

/* Run `got` carries exactly the series of `want` (in `full`'s run) that
 * are in names[], with the documented units and the same numbers. */
static void check_run_selection(const cJSON *got, const cJSON *full, const char *const *names, int n)
{
    int expected = 0;
    for (int i = 0; i < n; i++) {
        const cJSON *fs = at(full, "series", names[i], NULL), *gs = at(got, "series", names[i], NULL);
        const cJSON *gu = at(got, "units", names[i], NULL);
        CHECK((fs != NULL) == (gs != NULL));
        if (!fs || !gs)
            continue;
        expected++;
        CHECK(cJSON_IsString(gu) && strcmp(gu->valuestring, documented_unit(names[i])) == 0);
        const int len = cJSON_GetArraySize(fs);
        int same = len == cJSON_GetArraySize(gs);
        for (int j = 0; same && j < len; j++)
            same = cJSON_GetArrayItem(fs, j)->valuedouble == cJSON_GetArrayItem(gs, j)->valuedouble;
        CHECK(same);
    }
    CHECK(cJSON_GetArraySize(at(got, "series", NULL, NULL)) == expected);
    CHECK(cJSON_GetArraySize(at(got, "units", NULL, NULL)) == expected);
    CHECK(cJSON_Compare(at(got, "stats", NULL, NULL), at(full, "stats", NULL, NULL), 1));
    CHECK(cJSON_Compare(at(got, "robot", NULL, NULL), at(full, "robot", NULL, NULL), 1));
}

static void selection(void)
{
    static const char *const names[] = {"psi", "t", "F1", "mu_required1", "V1", "I2", "x"};
    const char *sel = "\"output\":{\"series\":[\"psi\",\"t\",\"F1\",\"mu_required1\",\"V1\",\"I2\",\"x\"]";
    const char *fields[] = {FIG4, MOTOR};
    for (int k = 0; k < 2; k++) {
        char body[2048], with[2048];
        snprintf(body, sizeof body, "{" THREE "%s}", fields[k]);
        snprintf(with, sizeof with, "{" THREE "%s,%s,\"divergence\":false}}", fields[k], sel);
        reply full = run(API_COMPARE, API_JSON, body), got = run(API_COMPARE, API_JSON, with);
        CHECK(full.status == 200 && got.status == 200);
        static const char *const models[] = {"exact", "approximate", "approximate_nonholonomic"};
        for (int m = 0; m < 3; m++)
            check_run_selection(at(got.json, "runs", models[m], NULL), at(full.json, "runs", models[m], NULL),
                                names, 7);
        /* the exact model has F1 (and, with a drive, mu_required1 and V1) */
        CHECK(at(got.json, "runs", "exact", "series") && at(at(got.json, "runs", "exact", "series"), "F1", NULL, NULL));
        CHECK(!at(at(got.json, "runs", "approximate", "series"), "F1", NULL, NULL));
        /* divergence: false keeps the scalars, exact, and drops the arrays */
        const cJSON *dg = at(got.json, "divergence", "approximate", NULL), *df = at(full.json, "divergence", "approximate", NULL);
        CHECK(dg && !at(dg, "position", NULL, NULL) && !at(dg, "heading", NULL, NULL) && at(df, "position", NULL, NULL));
        static const char *const scalars[] = {"max_position", "final_position", "max_heading", "final_heading"};
        for (int s = 0; s < 4; s++)
            CHECK(cJSON_Compare(at(dg, scalars[s], NULL, NULL), at(df, scalars[s], NULL, NULL), 1));
        reply_free(&full);
        reply_free(&got);
    }
    /* an empty selection: stats only */
    reply none = run(API_SIMULATE, API_JSON, "{" FIG4 ",\"output\":{\"series\":[]}}");
    CHECK(none.status == 200 && cJSON_GetArraySize(at(none.json, "series", NULL, NULL)) == 0 &&
          at(none.json, "stats", "steps", NULL));
    reply_free(&none);
}

/* Every number in the arrays of `text` (the series and divergence arrays:
 * the only arrays of a reply) has at most d significant digits. */
static int array_numbers_within(const char *text, int d)
{
    int depth = 0, bad = 0;
    for (const char *p = text; *p; p++) {
        if (*p == '[')
            depth++;
        else if (*p == ']')
            depth--;
        else if (depth > 0 && (*p == '-' || (*p >= '0' && *p <= '9'))) {
            size_t len = strspn(p, "-+.0123456789e");
            bad += significant_digits(p, len) > d;
            p += len - 1;
        }
    }
    return bad == 0;
}

/* |a - b| within half a unit of a's d-th digit: 0.5 10^(1-d) |a|, since
 * 10^E <= |a| for a's leading place E; plus b's own read-back rounding (a
 * d-digit decimal to the nearest double, 2^-53 relative). */
static int within_digits(double a, double b, int d)
{
    return fabs(a - b) <= 0.5 * pow(10, 1 - d) * fabs(a) * (1 + 0x1p-50) + 0x1p-53 * fabs(b);
}

static int arrays_within(const cJSON *full, const cJSON *got, int d)
{
    if (cJSON_GetArraySize(full) != cJSON_GetArraySize(got))
        return 0;
    int ok = 1;
    for (const cJSON *a = full->child, *b = got->child; a && b; a = a->next, b = b->next)
        ok &= within_digits(a->valuedouble, b->valuedouble, d);
    return ok;
}

static void digits_in_replies(void)
{
    static const int ds[] = {1, 3, 6, 10, 15};
    char body[2048], with[2048];
    snprintf(body, sizeof body, "{" THREE FIG4 "}");
    reply full = run(API_COMPARE, API_JSON, body);
    reply full_csv = run(API_COMPARE, API_CSV, body);
    CHECK(full.status == 200 && full_csv.status == 200);
    for (size_t i = 0; i < sizeof ds / sizeof ds[0]; i++) {
        const int d = ds[i];
        snprintf(with, sizeof with, "{" THREE FIG4 ",\"output\":{\"digits\":%d}}", d);
        reply got = run(API_COMPARE, API_JSON, with);
        CHECK(got.status == 200 && array_numbers_within(got.body, d));
        int ok = 1;
        for (const cJSON *r = at(full.json, "runs", NULL, NULL)->child; r; r = r->next) {
            const cJSON *g = at(got.json, "runs", r->string, NULL);
            for (const cJSON *s = at(r, "series", NULL, NULL)->child; s; s = s->next)
                ok &= arrays_within(s, at(g, "series", s->string, NULL), d);
            CHECK(cJSON_Compare(at(r, "stats", NULL, NULL), at(g, "stats", NULL, NULL), 1));
        }
        for (const cJSON *v = at(full.json, "divergence", NULL, NULL)->child; v; v = v->next) {
            const cJSON *g = at(got.json, "divergence", v->string, NULL);
            ok &= arrays_within(at(v, "position", NULL, NULL), at(g, "position", NULL, NULL), d);
            ok &= arrays_within(at(v, "heading", NULL, NULL), at(g, "heading", NULL, NULL), d);
            CHECK(cJSON_Compare(at(v, "max_position", NULL, NULL), at(g, "max_position", NULL, NULL), 1));
        }
        CHECK(ok);
        reply_free(&got);
        /* CSV: the same rows and cells, each within d digits of the full CSV's */
        reply csv = run(API_COMPARE, API_CSV, with);
        CHECK(csv.status == 200);
        const char *a = full_csv.body, *b = csv.body;
        CHECK(strncmp(a, b, (size_t)(strchr(a, '\n') - a + 1)) == 0); /* header */
        int cells = 0, near = 1;
        a = strchr(a, '\n') + 1, b = strchr(b, '\n') + 1;
        while (*a && *b) {
            if (strncmp(a, b, 5) == 0 && (*a == 'e' || *a == 'a')) { /* the model column */
                a = strchr(a, ',') + 1, b = strchr(b, ',') + 1;
                continue;
            }
            char *ea, *eb;
            const double x = strtod(a, &ea), y = strtod(b, &eb);
            near &= (ea == a) == (eb == b) && (ea == a || within_digits(x, y, d));
            near &= significant_digits(b, (size_t)(eb - b)) <= d;
            cells++;
            a = ea + (*ea != '\0'), b = eb + (*eb != '\0');
        }
        CHECK(near && cells > 3 * 201 * 18 && *a == '\0' && *b == '\0');
        reply_free(&csv);
    }
    reply_free(&full);
    reply_free(&full_csv);
}

/* CSV with a selection: exactly the picked columns, in the reply's order. */
static void csv_selection(void)
{
    reply r = run(API_COMPARE, API_CSV, "{" THREE FIG4 ",\"output\":{\"series\":[\"F2\",\"y\",\"t\"],\"digits\":4}}");
    CHECK(r.status == 200 && strncmp(r.body, "model,t,y,F2\n", 13) == 0);
    int rows = 0, bad = 0;
    for (const char *p = strchr(r.body, '\n') + 1; *p; p = strchr(p, '\n') + 1, rows++) {
        const char *nl = strchr(p, '\n');
        int commas = 0;
        for (const char *c = p; c < nl; c++)
            commas += *c == ',';
        /* exact rows have F2, the others an empty last cell */
        bad += commas != 3 || (strncmp(p, "exact,", 6) != 0) != (nl[-1] == ',');
    }
    CHECK(rows == 3 * 201 && bad == 0);
    reply_free(&r);
}

static void refusals(void)
{
    static const struct {
        api_kind kind;
        const char *output, *field;
    } cases[] = {
        {API_COMPARE, "{\"series\":[\"t\",\"speed\"]}", "output.series[1]"},
        {API_COMPARE, "{\"series\":[\"x\",\"x\"]}", "output.series[1]"},
        {API_COMPARE, "{\"digits\":0}", "output.digits"},
        {API_COMPARE, "{\"digits\":18}", "output.digits"},
        {API_COMPARE, "{\"digits\":2.5}", "output.digits"},
        {API_COMPARE, "{\"divergence\":1}", "output.divergence"},
        {API_SIMULATE, "{\"divergence\":false}", "output.divergence"},
        {API_SIMULATE, "{\"series\":[\"t\"],\"fields\":[]}", "output.fields"},
    };
    for (size_t i = 0; i < sizeof cases / sizeof cases[0]; i++) {
        char body[1024];
        snprintf(body, sizeof body, "{" FIG4 ",\"output\":%s}", cases[i].output);
        reply r = run(cases[i].kind, API_JSON, body);
        CHECK(r.status == 422 && strcmp(error_field(&r), cases[i].field) == 0);
        if (r.status != 422 || strcmp(error_field(&r), cases[i].field) != 0)
            fprintf(stderr, "case %zu: %d %s\n", i, r.status, r.body);
        reply_free(&r);
    }
    /* a sweep replies with a map, not series: its base may not carry output */
    api_limits lim;
    api_limits_default(&lim);
    const char *sw = "{\"base\":{" FIG4 ",\"output\":{\"digits\":3}},\"parameters\":[{\"path\":\"/t_end\",\"values\":[2]}]}";
    sweep s;
    api_error err;
    const int rc = sweep_decode(sw, strlen(sw), &lim, 100, &s, &err);
    CHECK(rc == -EINVAL && err.status == 422 && err.field[0] && strcmp(err.field, "output") == 0);
    if (rc == 0)
        sweep_free(&s);
}

/* The one reservation still holds with picked series and digits, every
 * number at its longest text; and a selection reserves less. */
static void bound_holds(void)
{
    static const char *const outputs[] = {"", ",\"output\":{\"digits\":1}", ",\"output\":{\"digits\":6}",
                                          ",\"output\":{\"digits\":16,\"divergence\":false}",
                                          ",\"output\":{\"series\":[\"t\",\"F4\",\"x\"],\"digits\":6}",
                                          ",\"output\":{\"series\":[]}"};
    api_limits lim;
    api_limits_default(&lim);
    size_t all_bound = 0;
    for (size_t i = 0; i < sizeof outputs / sizeof outputs[0]; i++) {
        char body[1024];
        snprintf(body, sizeof body, "{" THREE FIG4 "%s}", outputs[i]);
        api_request req;
        api_error err;
        CHECK(api_request_decode(body, strlen(body), API_COMPARE, &lim, &req, &err) == 0);
        const size_t bound = api_response_bound(&req);
        if (i == 0)
            all_bound = bound;
        else if (strstr(outputs[i], "series"))
            CHECK(bound < all_bound / 2);
        /* the longest text at each digit count: "-1.2345e-308"-like; t the
         * same in every run (the divergence needs it) */
        const double longest = -2.2250738585072014e-308;
        sim_result runs[3];
        memset(runs, 0, sizeof runs);
        for (int m = 0; m < req.model_count; m++) {
            sim_result *r = &runs[m];
            r->model = req.models[m];
            r->robot = req.sim.robot;
            r->samples = req.sim.samples;
            r->series_count = sim_series_layout(&req.sim, r->model, r->series);
            r->data = bulk_alloc((size_t)r->series_count * r->samples * sizeof(double));
            for (size_t j = 0; j < (size_t)r->series_count * r->samples; j++)
                r->data[j] = j < r->samples ? longest : (m ? -1.0000000000000002e-300 : longest);
        }
        for (int f = 0; f < 2; f++) {
            api_response out;
            memset(&out, 0, sizeof out);
            const int rc = api_encode(&req, runs, f ? API_CSV : API_JSON, &out);
            CHECK(rc == 0 && out.len < bound);
            api_response_free(&out);
        }
        api_results_free(runs, req.model_count);
        api_request_free(&req);
    }
}

/* api/openapi.json's SeriesName lists every series the API writes, in order. */
static void document_names_the_series(const char *path)
{
    FILE *f = fopen(path, "rb");
    CHECK(f != NULL);
    if (!f)
        return;
    static char text[1 << 20];
    const size_t n = fread(text, 1, sizeof text - 1, f);
    fclose(f);
    text[n] = '\0';
    cJSON *doc = cJSON_Parse(text);
    const cJSON *names = at(at(doc, "components", "schemas", "SeriesName"), "enum", NULL, NULL);
    CHECK(cJSON_GetArraySize(names) == SIM_SERIES_COUNT);
    int k = 0, same = 1;
    for (const cJSON *c = names ? names->child : NULL; c; c = c->next, k++) {
        sim_series s;
        same &= cJSON_IsString(c) && api_output_series_named(c->valuestring, &s) == 0 && s == (sim_series)k;
    }
    CHECK(same && k == SIM_SERIES_COUNT);
    cJSON_Delete(doc);
}

int main(int argc, char **argv)
{
    digits_against_oracle();
    default_unchanged(API_COMPARE, THREE FIG4);
    default_unchanged(API_COMPARE, MOTOR);
    default_unchanged(API_SIMULATE, MOTOR);
    selection();
    digits_in_replies();
    csv_selection();
    refusals();
    bound_holds();
    CHECK(argc > 1); /* usage: test_output api/openapi.json */
    if (argc > 1)
        document_names_the_series(argv[1]);
    return check_summary("test_output");
}
