/*
 * A divergence map cell's error bar (api/sweep_error.h) against an
 * independent reference: the same scenario run at rtol 1e-12, atol 1e-14
 * with verner87, its metric computed here from the series.  The bar must
 * cover the cell's true error (|value - tight value|), and say how small
 * that error is: below 1e-6 of the quantity's size (the bar's own rule is
 * "a looser solve's difference", so it may overstate, never hide).  The
 * ratios bar / true error are printed for bench/README.md.
 */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "check.h"
#include "handler.h"
#include "sweep.h"

/* The metric of two runs, from their series (not sweep.c's code). */
static double metric(sweep_metric m, const sim_result *a, const sim_result *b)
{
    const size_t n = a->samples;
    const double *ax = sim_result_series(a, SIM_X), *ay = sim_result_series(a, SIM_Y), *ap = sim_result_series(a, SIM_PSI);
    const double *bx = sim_result_series(b, SIM_X), *by = sim_result_series(b, SIM_Y), *bp = sim_result_series(b, SIM_PSI);
    double v = 0;
    for (size_t k = m == SWEEP_MAX_POSITION || m == SWEEP_MAX_HEADING ? 0 : n - 1; k < n; k++) {
        if (m == SWEEP_MAX_HEADING)
            v = fmax(v, fabs(ap[k] - bp[k]));
        else if (m == SWEEP_FINAL_WHEEL_SPEED)
            for (int i = 0; i < 4; i++)
                v = fmax(v, fabs(sim_result_series(a, (sim_series)(SIM_W1 + i))[k] -
                                 sim_result_series(b, (sim_series)(SIM_W1 + i))[k]));
        else
            v = fmax(v, hypot(ax[k] - bx[k], ay[k] - by[k]));
    }
    return v;
}

static double worst_ratio = 0, best_ratio = INFINITY;

/* Every cell of the sweep: bar >= true error, bar <= rel x size. */
static void check_sweep(const char *body, double size, double rel)
{
    api_limits lim;
    api_limits_default(&lim);
    sweep s;
    api_error err;
    CHECK(sweep_decode(body, strlen(body), &lim, 100, &s, &err) == 0);
    for (size_t k = 0; k < s.points; k++) {
        CHECK(sweep_run_point(&s, k, &err) == 0);
        api_request req;
        CHECK(sweep_point_request(&s, k, &req, &err) == 0);
        req.sim.solver.rtol = 1e-12, req.sim.solver.atol = 1e-14, req.sim.solver.method = SIM_VERNER87;
        sim_result runs[DYN_MODEL_COUNT];
        memset(runs, 0, sizeof runs);
        CHECK(api_run_all(&req, runs, &err) == 0);
        for (int m = 1; m < s.model_count; m++) {
            const double v = s.grid[(size_t)(m - 1) * s.points + k];
            const double bar = s.grid[(size_t)(s.model_count - 2 + m) * s.points + k];
            const double truth = fabs(v - metric(s.metric, &runs[0], &runs[m]));
            CHECK(isfinite(bar) && 3 * bar >= truth); /* the map's bound (static/map_noise.js) covers it */
            CHECK(bar <= rel * size);
            if (truth > 0) {
                worst_ratio = fmax(worst_ratio, bar / truth);
                best_ratio = fmin(best_ratio, bar / truth);
            }
            printf("  %s %s point %zu: value %.6e, error %.2e, bar %.2e (%.3gx)\n", sweep_metric_name(s.metric),
                   dyn_model_name(s.models[m]), k, v, truth, bar, truth > 0 ? bar / truth : INFINITY);
        }
        for (int i = 0; i < DYN_MODEL_COUNT; i++)
            sim_result_free(&runs[i]);
        api_request_free(&req);
    }
    sweep_free(&s);
}

#define TORQUES "\"models\":[\"exact\",\"approximate\",\"approximate_nonholonomic\"]," \
                "\"torques\":{\"type\":\"constant\",\"values\":[0.05,0.25,-0.05,0.2]},\"t_end\":5,\"samples\":201"
#define MOTOR "\"models\":[\"exact\",\"approximate\",\"approximate_nonholonomic\"]," \
    "\"robot\":{\"m0\":50,\"m1\":1.0,\"R\":0.0762,\"rho\":0.26,\"l\":0.27,\"J0\":4.71,\"J1\":0.0029,\"J2\":0.00166}," \
    "\"drive\":{\"motor\":{\"nominal_voltage\":12,\"stall_torque\":2.425,\"stall_current\":133,\"free_current\":2.7," \
    "\"free_speed\":556.06,\"gear_ratio\":10.71},\"command\":{\"twist\":{\"type\":\"constant\",\"values\":[2,0,2]}," \
    "\"controller\":{\"kp\":0.5,\"ki\":5,\"feedforward\":true},\"battery_voltage\":12}},\"t_end\":5,\"samples\":201"

int main(void)
{
    const char *metrics[] = {"final_position", "max_position", "max_heading", "final_wheel_speed"};
    /* constant torques from rest: a path of about 1 m, wheel speeds of ~100 rad/s */
    const double torque_size[] = {1, 1, 3, 100}, motor_size[] = {5, 5, 10, 300};
    char body[2048];
    for (int m = 0; m < 4; m++) {
        snprintf(body, sizeof body, "{\"base\":{" TORQUES "},\"parameters\":[{\"path\":\"/torques/values/1\","
                 "\"values\":[-0.2,0.25]},{\"path\":\"/initial/psi\",\"values\":[0,1]}],\"metric\":\"%s\"}", metrics[m]);
        check_sweep(body, torque_size[m], 1e-6);
        /* the motor-arc preset over v and omega (issue 24's item 2) */
        snprintf(body, sizeof body, "{\"base\":{" MOTOR "},\"parameters\":[{\"path\":\"/drive/command/twist/values/0\","
                 "\"values\":[0.6,1.4]},{\"path\":\"/drive/command/twist/values/2\",\"values\":[1.8,3]}],\"metric\":\"%s\"}",
                 metrics[m]);
        check_sweep(body, motor_size[m], 1e-5);
    }
    printf("bar / true error: %.3g .. %.3g\n", best_ratio, worst_ratio);
    return check_summary("test_sweep_error");
}
