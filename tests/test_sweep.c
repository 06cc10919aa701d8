/*
 * Divergence maps (api/sweep.c): a sweep's cells equal direct comparisons of
 * the same scenarios; on the paper's coincidence line (translational torques
 * with M1 = M4, M2 = M3, eqs. (73), (79), (68)) the divergence is zero to
 * solver tolerance while it is not off the line; JSON Pointers create missing
 * members; bad sweeps are refused naming the parameter; pointers follow
 * RFC 6901's index grammar.
 */
#include <stdio.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include <cjson/cJSON.h>

#include "check.h"
#include "bulk.h"
#include "divergence.h"
#include "sweep.h"

static double direct_final_position(double M1, double M2, double M3, double M4, double m0)
{
    sim_request r;
    sim_request_init(&r);
    const double M[4] = {M1, M2, M3, M4};
    memcpy(r.torques.constant, M, sizeof M);
    r.robot.m0 = m0;
    r.t_end = 2;
    r.samples = 41;
    sim_result e, a;
    CHECK(sim_run(&r, DYN_EXACT, &e, NULL) == 0);
    CHECK(sim_run(&r, DYN_APPROXIMATE, &a, NULL) == 0);
    divergence d;
    CHECK(divergence_compute(&e, &a, &d) == 0);
    double v = d.final_position;
    divergence_free(&d);
    sim_result_free(&e);
    sim_result_free(&a);
    return v;
}

static int decode(const char *body, sweep *s, api_error *err)
{
    api_limits lim;
    api_limits_default(&lim);
    return sweep_decode(body, strlen(body), &lim, 2500, s, err);
}

#define PBASE "{\"base\":{\"torques\":{\"type\":\"constant\",\"values\":[0,0,0,0]},\"t_end\":1},"

/* A sweep over one path; returns sweep_decode's rc, err filled. */
static int decode_path(const char *path, api_error *err)
{
    char body[512];
    snprintf(body, sizeof body, PBASE "\"parameters\":[{\"path\":\"%s\",\"values\":[0.1]}]}", path);
    sweep s;
    int rc = decode(body, &s, err);
    if (rc == 0)
        sweep_free(&s);
    return rc;
}

/* RFC 6901 section 4: an array index is "0" or [1-9][0-9]*, and must name
 * an element that exists.  Each refusal names the parameter; the indexes
 * that once slipped through strtol + an int cast are here by value. */
static void test_pointer_grammar(void)
{
    api_error err;
    CHECK(decode_path("/torques/values/0", &err) == 0);
    CHECK(decode_path("/torques/values/3", &err) == 0);
    const char *bad[] = {
        "/torques/values/4",          /* past the end of four torques */
        "/torques/values/4294967296", /* 2^32: was values[0] after the int cast */
        "/torques/values/18446744073709551617", /* 2^64 + 1: overflows a size_t */
        "/torques/values/+1",         /* sign: strtol accepted it */
        "/torques/values/ 1",         /* space: strtol skipped it */
        "/torques/values/-0",
        "/torques/values/01",         /* leading zero */
        "/torques/values/-",          /* "past the end": names no number */
        "/torques/values/",           /* empty token */
        "/torques/values/1e0",
    };
    for (size_t i = 0; i < sizeof bad / sizeof bad[0]; i++) {
        int rc = decode_path(bad[i], &err);
        CHECK(rc == -22 && strcmp(err.field, "parameters[0]") == 0);
        if (rc != -22)
            fprintf(stderr, "accepted %s\n", bad[i]);
    }
    sweep s;
    /* the same path twice */
    CHECK(decode(PBASE "\"parameters\":[{\"path\":\"/t_end\",\"values\":[1]},"
                 "{\"path\":\"/t_end\",\"values\":[2]}]}", &s, &err) == -22);
    CHECK(strcmp(err.field, "parameters[1]") == 0 && strstr(err.message, "same path"));
    /* duplicate keys: in a parameter, and in the sweep object */
    CHECK(decode(PBASE "\"parameters\":[{\"path\":\"/t_end\",\"path\":\"/samples\",\"values\":[2]}]}",
                 &s, &err) == -22);
    CHECK(strcmp(err.field, "parameters[0]") == 0);
    CHECK(decode(PBASE "\"parameters\":[{\"path\":\"/t_end\",\"values\":[2]}],\"metric\":\"max_position\","
                 "\"metric\":\"max_heading\"}", &s, &err) == -22);
    CHECK(strcmp(err.code, "invalid_value") == 0);
    /* trailing text after the sweep (the shared parser checks it) */
    CHECK(decode(PBASE "\"parameters\":[{\"path\":\"/t_end\",\"values\":[2]}]} x", &s, &err) == -22);
    CHECK(strcmp(err.code, "invalid_json") == 0);
}

int main(void)
{
    sweep s;
    api_error err;
    /* one parameter, and a missing /robot member created on the way */
    const char *one = "{\"base\":{\"models\":[\"exact\",\"approximate\"],\"torques\":{\"type\":\"constant\","
                      "\"values\":[0.05,0.25,-0.05,0.2]},\"t_end\":2,\"samples\":41},"
                      "\"parameters\":[{\"path\":\"/torques/values/0\",\"from\":-0.1,\"to\":0.1,\"steps\":5},"
                      "{\"path\":\"/robot/m0\",\"values\":[2,3.1]}],\"metric\":\"final_position\"}";
    CHECK(decode(one, &s, &err) == 0);
    CHECK(s.points == 10 && s.n[0] == 5 && s.n[1] == 2);
    for (size_t k = 0; k < s.points; k++)
        CHECK(sweep_run_point(&s, k, &err) == 0);
    for (size_t r = 0; r < 5; r++)
        for (size_t c = 0; c < 2; c++) {
            double want = direct_final_position(s.axis[0][r], 0.25, -0.05, 0.2, s.axis[1][c]);
            CHECK(s.grid[r * 2 + c] == want); /* the same computation, bit for bit */
        }
    outbuf b;
    outbuf_init(&b, 0);
    CHECK(sweep_write_json(&b, &s) == 0);
    char *json = outbuf_steal(&b, NULL);
    /* the axes as run, and a 5 x 2 grid of numbers */
    cJSON *j = cJSON_Parse(json);
    cJSON *axes = cJSON_GetObjectItem(j, "axes"), *grid = cJSON_GetObjectItem(cJSON_GetObjectItem(j, "grid"), "approximate");
    CHECK(cJSON_GetArraySize(cJSON_GetArrayItem(axes, 0)) == 5 && cJSON_GetArraySize(cJSON_GetArrayItem(axes, 1)) == 2);
    CHECK(fabs(cJSON_GetArrayItem(cJSON_GetArrayItem(axes, 0), 3)->valuedouble - 0.05) < 1e-15);
    CHECK(cJSON_GetArraySize(grid) == 5 && cJSON_GetArraySize(cJSON_GetArrayItem(grid, 4)) == 2);
    CHECK(cJSON_GetArrayItem(cJSON_GetArrayItem(grid, 4), 1)->valuedouble == s.grid[9]);
    cJSON_Delete(j);
    bulk_free(json);
    sweep_free(&s);

    /* coincidence: M1 = M4 = 0.1, M2 = M3 swept on both axes */
    const char *diag = "{\"base\":{\"torques\":{\"type\":\"constant\",\"values\":[0.1,0,0,0.1]},\"t_end\":3,\"samples\":61,"
                       "\"solver\":{\"rtol\":1e-10,\"atol\":1e-13}},"
                       "\"parameters\":[{\"path\":\"/torques/values/1\",\"values\":[-0.1,0,0.05,0.1]},"
                       "{\"path\":\"/torques/values/2\",\"values\":[-0.1,0,0.05,0.1]}],\"metric\":\"max_position\"}";
    CHECK(decode(diag, &s, &err) == 0);
    for (size_t k = 0; k < s.points; k++)
        CHECK(sweep_run_point(&s, k, &err) == 0);
    double on = 0, off = INFINITY;
    for (size_t r = 0; r < 4; r++)
        for (size_t c = 0; c < 4; c++) {
            double v = s.grid[r * 4 + c];
            if (r == c)
                on = fmax(on, v);
            else
                off = fmin(off, v);
        }
    printf("# coincidence line: max divergence on it %.3g m, least off it %.3g m\n", on, off);
    CHECK(on < 1e-8);   /* zero to solver tolerance (rtol 1e-10 over 3 s) */
    CHECK(off > 1e-4);  /* and clearly not zero off the line */
    sweep_free(&s);

    /* from/to/steps axes are the decimal values a student typed, not
     * -0.060000000000000005: rounded to 15 significant digits */
    CHECK(decode("{\"base\":{\"torques\":{\"type\":\"constant\",\"values\":[0,0,0,0]},\"t_end\":1},"
                 "\"parameters\":[{\"path\":\"/torques/values/1\",\"from\":-0.1,\"to\":0.1,\"steps\":11}]}",
                 &s, &err) == 0);
    CHECK(s.axis[0][2] == -0.06 && s.axis[0][3] == -0.04 && s.axis[0][5] == 0 && s.axis[0][8] == 0.06);
    sweep_free(&s);

    /* refusals */
    CHECK(decode("{\"base\":{\"torques\":{\"type\":\"constant\",\"values\":[0,0,0,0]},\"t_end\":1},"
                 "\"parameters\":[{\"path\":\"/torques/type\",\"values\":[1]}]}", &s, &err) == -22);
    CHECK(strcmp(err.field, "parameters[0]") == 0);
    CHECK(decode("{\"base\":{\"torques\":{\"type\":\"constant\",\"values\":[0,0,0,0]},\"t_end\":1},"
                 "\"parameters\":[{\"path\":\"/t_end\",\"from\":1,\"to\":2,\"steps\":1000},"
                 "{\"path\":\"/samples\",\"from\":2,\"to\":9,\"steps\":8}]}", &s, &err) == -22);
    CHECK(strcmp(err.code, "limit_exceeded") == 0);
    CHECK(decode("{\"base\":{\"torques\":{\"type\":\"constant\",\"values\":[0,0,0,0]},\"t_end\":1},"
                 "\"parameters\":[{\"path\":\"/robot/m0\",\"values\":[2,-1]}]}", &s, &err) == -22);
    CHECK(strcmp(err.field, "parameters[0]") == 0 && strstr(err.message, "robot.m0"));
    /* the trusted decode (a spec this server wrote, read back from Redis)
     * skips exactly that check, and still checks the structure; the bad
     * point then fails when it runs */
    {
        const char *bad_axis = "{\"base\":{\"torques\":{\"type\":\"constant\",\"values\":[0,0,0,0]},\"t_end\":1},"
                               "\"parameters\":[{\"path\":\"/robot/m0\",\"values\":[2,-1]}]}";
        api_limits lim;
        api_limits_default(&lim);
        CHECK(sweep_decode_trusted(bad_axis, strlen(bad_axis), &lim, 2500, &s, &err) == 0);
        CHECK(s.points == 2 && s.axis[0][0] == 2 && s.axis[0][1] == -1);
        CHECK(sweep_run_point(&s, 0, &err) == 0);
        CHECK(sweep_run_point(&s, 1, &err) != 0 && strstr(err.message, "robot.m0"));
        sweep_free(&s);
        CHECK(sweep_decode_trusted("[1]", 3, &lim, 2500, &s, &err) == -22);
        const char *no_path = "{\"base\":{\"t_end\":1},\"parameters\":[{\"values\":[1]}]}";
        CHECK(sweep_decode_trusted(no_path, strlen(no_path), &lim, 2500, &s, &err) == -22);
    }
    CHECK(decode("{\"base\":{\"torques\":{\"type\":\"constant\",\"values\":[0,0,0,0]},\"t_end\":1},"
                 "\"parameters\":[{\"path\":\"/t_end\",\"values\":[1]}],\"metric\":\"fastest\"}", &s, &err) == -22);
    CHECK(strcmp(err.field, "metric") == 0);
    CHECK(decode("[1]", &s, &err) == -22);
    test_pointer_grammar();
    return check_summary("test_sweep");
}
