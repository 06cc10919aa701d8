/*
 * A divergence map cell's error bar (api/sweep_error.h) against an
 * independent reference: the same scenario run at rtol 1e-12, atol 1e-14
 * with verner87, its metric computed here from the series.  The page's
 * bound, 3 x the bar (static/map_noise.js), must cover the cell's true
 * error (|value - tight value|): an understated bar colours noise.  And
 * it must say how small that error is (issue 24, item 2): wherever the bar
 * is within 10x of deciding the cell's colour (value <= 30 bars), the
 * bound is at most 10x the larger of the true error and the rounding floor
 * ROUNDING_FLOOR x eps x the quantity's size (at least 1 m, rad or rad/s:
 * a quantity near zero still carries the rounding of the rest of the
 * state, e.g. a heading of 0 in 1e-14 rad noise).  The floor: tight runs of
 * these scenarios that differ only in their step sequence (rtol 1e-12
 * against 1e-11, or every 10th sample) disagree by up to ~4000 eps x size
 * (a few hundred steps' rounding, amplified where the robot spins up), so
 * a "true error" below about that is the reference's own noise and a 10x
 * statement about it cannot be checked.  On today's main (the loose bar
 * alone) the motor-arc heading map's bound is up to 1e5x the true error,
 * and this test fails.  The ratios are printed for bench/README.md.
 */
#include <float.h>
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "check.h"
#include "handler.h"
#include "sweep.h"

#define ROUNDING_FLOOR 8192.0

/* The metric of two runs, from their series (not sweep.c's code); *size
 * gets the larger of the two runs' quantity over the samples it reads. */
static double metric(sweep_metric m, const sim_result *a, const sim_result *b, double *size)
{
    const size_t n = a->samples;
    const double *ax = sim_result_series(a, SIM_X), *ay = sim_result_series(a, SIM_Y), *ap = sim_result_series(a, SIM_PSI);
    const double *bx = sim_result_series(b, SIM_X), *by = sim_result_series(b, SIM_Y), *bp = sim_result_series(b, SIM_PSI);
    double v = 0, big = 0;
    for (size_t k = m == SWEEP_MAX_POSITION || m == SWEEP_MAX_HEADING ? 0 : n - 1; k < n; k++) {
        if (m == SWEEP_MAX_HEADING) {
            v = fmax(v, fabs(ap[k] - bp[k]));
            big = fmax(big, fmax(fabs(ap[k]), fabs(bp[k])));
        } else if (m == SWEEP_FINAL_WHEEL_SPEED) {
            for (int i = 0; i < 4; i++) {
                const double wa = sim_result_series(a, (sim_series)(SIM_W1 + i))[k];
                const double wb = sim_result_series(b, (sim_series)(SIM_W1 + i))[k];
                v = fmax(v, fabs(wa - wb));
                big = fmax(big, fmax(fabs(wa), fabs(wb)));
            }
        } else {
            v = fmax(v, hypot(ax[k] - bx[k], ay[k] - by[k]));
            big = fmax(big, fmax(hypot(ax[k], ay[k]), hypot(bx[k], by[k])));
        }
    }
    *size = big;
    return v;
}

/* What a sweep is checked for: every bar <= rel x size (0: not checked);
 * within10: the 10x rule above. */
typedef struct expect {
    const char *name;
    double size, rel;
    int within10;
} expect;

static double worst_ratio = 0, best_ratio = INFINITY;
static int decided_cells, over_10x;

/* Cell k, model m: value v, bar, against the tight runs a, b. */
static void check_cell(const sweep *s, const expect *x, size_t k, int m, double v, double bar, const sim_result *a,
                       const sim_result *b)
{
    double size;
    const double truth = fabs(v - metric(s->metric, a, b, &size)), bound = 3 * bar;
    /* the map's bound covers it; so a grey cell's "below v + bound"
     * (static/map_noise.js) holds for the tight gap too */
    CHECK(isfinite(bar) && bound >= truth);
    if (!(bound >= truth))
        fprintf(stderr, "  not covered: point %zu model %d value %.6e error %.2e bound %.2e\n", k, m, v, truth, bound);
    if (x->rel > 0)
        CHECK(bar <= x->rel * x->size);
    const double floor = ROUNDING_FLOOR * DBL_EPSILON * fmax(size, 1.0);
    if (x->within10 && v <= 30 * bar) {
        decided_cells++;
        const int ok = bound <= 10 * fmax(truth, floor);
        over_10x += !ok;
        CHECK(ok);
        if (!ok)
            fprintf(stderr, "  over 10x: point %zu model %d value %.6e error %.2e floor %.2e bound %.2e\n", k, m, v,
                    truth, floor, bound);
    }
    if (truth > floor) {
        worst_ratio = fmax(worst_ratio, bound / truth);
        best_ratio = fmin(best_ratio, bound / truth);
    }
    printf("  %s %s point %zu: value %.6e, error %.2e, floor %.1e, bound %.2e (%.3gx)\n", sweep_metric_name(s->metric),
           dyn_model_name(s->models[m]), k, v, truth, floor, bound, truth > 0 ? bound / truth : INFINITY);
}

/* Every cell of the sweep against its tight runs. */
static void check_sweep(const char *body, const expect *x)
{
    api_limits lim;
    api_limits_default(&lim);
    sweep s;
    api_error err;
    CHECK(sweep_decode(body, strlen(body), &lim, 100, &s, &err) == 0);
    printf("sweep %s %s\n", x->name, sweep_metric_name(s.metric));
    for (size_t k = 0; k < s.points; k++) {
        CHECK(sweep_run_point(&s, k, &err) == 0);
        api_request req;
        CHECK(sweep_point_request(&s, k, &req, &err) == 0);
        req.sim.solver.rtol = 1e-12, req.sim.solver.atol = 1e-14, req.sim.solver.method = SIM_VERNER87;
        sim_result runs[DYN_MODEL_COUNT];
        memset(runs, 0, sizeof runs);
        CHECK(api_run_all(&req, runs, &err) == 0);
        for (int m = 1; m < s.model_count; m++)
            check_cell(&s, x, k, m, s.grid[(size_t)(m - 1) * s.points + k],
                       s.grid[(size_t)(s.model_count - 2 + m) * s.points + k], &runs[0], &runs[m]);
        for (int i = 0; i < DYN_MODEL_COUNT; i++)
            sim_result_free(&runs[i]);
        api_request_free(&req);
    }
    sweep_free(&s);
}

#define MODELS "\"models\":[\"exact\",\"approximate\",\"approximate_nonholonomic\"],"
#define TORQUES MODELS "\"torques\":{\"type\":\"constant\",\"values\":[0.05,0.25,-0.05,0.2]},\"t_end\":5,\"samples\":201"
#define ROBOT "\"robot\":{\"m0\":50,\"m1\":1.0,\"R\":0.0762,\"rho\":0.26,\"l\":0.27,\"J0\":4.71,\"J1\":0.0029,\"J2\":0.00166},"
#define CIM "\"motor\":{\"nominal_voltage\":12,\"stall_torque\":2.425,\"stall_current\":133,\"free_current\":2.7," \
    "\"free_speed\":556.06,\"gear_ratio\":10.71"
#define ARC_COMMAND ",\"command\":{\"twist\":{\"type\":\"constant\",\"values\":[2,0,2]}," \
    "\"controller\":{\"kp\":0.5,\"ki\":5,\"feedforward\":true},\"battery_voltage\":12}},\"t_end\":5,\"samples\":201"
#define MOTOR MODELS ROBOT "\"drive\":{" CIM "}" ARC_COMMAND
/* presets/72-motor-arc.json as the page maps it (201 samples) */
#define MOTOR_ARC MODELS ROBOT "\"drive\":{" CIM ",\"efficiency\":1}" ARC_COMMAND
#define STEPS8 "[0.2,0.6,1.0,1.4,1.8,2.2,2.6,3.0]"
#define STEPS6 "[-0.1,-0.06,-0.02,0.02,0.06,0.1]"

/* The 2 x 2 sweeps of every metric: coverage and a size rule. */
static void small_sweeps(void)
{
    const char *metrics[] = {"final_position", "max_position", "max_heading", "final_wheel_speed"};
    /* constant torques from rest: a path of about 1 m, wheel speeds of ~100 rad/s */
    const double torque_size[] = {1, 1, 3, 100}, motor_size[] = {5, 5, 10, 300};
    char body[2048];
    for (int m = 0; m < 4; m++) {
        snprintf(body, sizeof body, "{\"base\":{" TORQUES "},\"parameters\":[{\"path\":\"/torques/values/1\","
                 "\"values\":[-0.2,0.25]},{\"path\":\"/initial/psi\",\"values\":[0,1]}],\"metric\":\"%s\"}", metrics[m]);
        check_sweep(body, &(expect){"torques 2x2", torque_size[m], 1e-6, 1});
        snprintf(body, sizeof body, "{\"base\":{" MOTOR "},\"parameters\":[{\"path\":\"/drive/command/twist/values/0\","
                 "\"values\":[0.6,1.4]},{\"path\":\"/drive/command/twist/values/2\",\"values\":[1.8,3]}],\"metric\":\"%s\"}",
                 metrics[m]);
        check_sweep(body, &(expect){"motor 2x2", motor_size[m], 1e-5, 1});
    }
}

/* Issue 24's item 2: motor-arc over v x omega (8 x 8), and Figure 4 over
 * M2 x M3 (6 x 6), in the metrics the issue names. */
static void issue_maps(void)
{
    const char *arc[] = {"max_heading", "final_position", "max_position"}, *fig4[] = {"final_position", "max_heading"};
    char body[2048];
    for (int m = 0; m < 3; m++) {
        snprintf(body, sizeof body, "{\"base\":{" MOTOR_ARC "},\"parameters\":[{\"path\":\"/drive/command/twist/values/0\","
                 "\"values\":" STEPS8 "},{\"path\":\"/drive/command/twist/values/2\",\"values\":" STEPS8 "}],"
                 "\"metric\":\"%s\"}", arc[m]);
        check_sweep(body, &(expect){"motor-arc 8x8", 0, 0, 1});
    }
    for (int m = 0; m < 2; m++) {
        snprintf(body, sizeof body, "{\"base\":{" TORQUES "},\"parameters\":[{\"path\":\"/torques/values/1\",\"values\":"
                 STEPS6 "},{\"path\":\"/torques/values/2\",\"values\":" STEPS6 "}],\"metric\":\"%s\"}", fig4[m]);
        check_sweep(body, &(expect){"figure4 6x6", 0, 0, 1});
    }
}

int main(void)
{
    small_sweeps();
    issue_maps();
    printf("bound / true error above the floor: %.3g .. %.3g; %d cells within 10x of deciding, %d of them over 10x\n",
           best_ratio, worst_ratio, decided_cells, over_10x);
    return check_summary("test_sweep_error");
}
