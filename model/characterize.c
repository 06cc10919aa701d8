/* characterize.c - SysId's tests on the model (see characterize.h). */
#include "characterize.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "linsolve.h"

static const char *const direction_names[CHAR_DIRECTION_COUNT] = {"forward", "strafe", "rotation"};

/* The voltage signs of each pure motion: (11) for (1,0,0), (0,1,0), (0,0,1). */
static const double direction_signs[CHAR_DIRECTION_COUNT][4] = {
    {1, 1, 1, 1}, {-1, 1, 1, -1}, {-1, 1, -1, 1}};

static const sim_series direction_velocity[CHAR_DIRECTION_COUNT] = {SIM_V_XI, SIM_V_ETA, SIM_OMEGA};

const char *char_direction_name(char_direction d)
{
    return (unsigned)d < CHAR_DIRECTION_COUNT ? direction_names[d] : NULL;
}

void char_options_default(char_options *o)
{
    *o = (char_options){.ramp_rate = 1.0, .ramp_time = 10.0, .step_voltage = 7.0,
                        .step_time = 3.0, .sample_rate = 1000.0};
}

/* Normal equations of the fit V = kS sgn(v) + kV v + kA a. */
typedef struct normal_eq {
    double xtx[9], xty[3], sum_y, sum_yy;
    size_t n;
} normal_eq;

/* Adds one test's samples to the fit (central differences for a). */
static void add_samples(normal_eq *ne, const sim_result *r, char_direction d)
{
    const double *v = sim_result_series(r, direction_velocity[d]);
    const double *t = sim_result_series(r, SIM_T);
    double vmax = 0;
    for (size_t j = 0; j < r->samples; j++)
        vmax = fmax(vmax, fabs(v[j]));
    for (size_t j = 1; j + 1 < r->samples; j++) {
        if (fabs(v[j]) < 1e-3 * vmax)
            continue; /* SysId drops the samples of a robot at rest */
        double V = 0;
        for (int i = 0; i < 4; i++)
            V += direction_signs[d][i] * sim_result_series(r, (sim_series)(SIM_V1 + i))[j] / 4.0;
        const double x[3] = {copysign(1.0, v[j]), v[j], (v[j + 1] - v[j - 1]) / (t[j + 1] - t[j - 1])};
        for (int p = 0; p < 3; p++) {
            for (int q = 0; q < 3; q++)
                ne->xtx[3 * p + q] += x[p] * x[q];
            ne->xty[p] += x[p] * V;
        }
        ne->sum_y += V, ne->sum_yy += V * V, ne->n++;
    }
}

static int solve_fit(normal_eq *ne, char_fit *f)
{
    double a[9], b[3];
    memcpy(a, ne->xtx, sizeof a);
    memcpy(b, ne->xty, sizeof b);
    if (ne->n < 3 || linsolve_dense(3, a, b) != 0)
        return -EINVAL;
    f->kS = b[0], f->kV = b[1], f->kA = b[2], f->points = ne->n;
    /* SS_res = y'y - 2 b'X'y + b'X'X b */
    double res = ne->sum_yy, tot = ne->sum_yy - ne->sum_y * ne->sum_y / (double)ne->n;
    for (int p = 0; p < 3; p++) {
        res -= 2 * b[p] * ne->xty[p];
        for (int q = 0; q < 3; q++)
            res += b[p] * ne->xtx[3 * p + q] * b[q];
    }
    f->r2 = tot > 0 ? 1.0 - fmax(res, 0.0) / tot : 1.0;
    return 0;
}

/* One test: the base's robot, drive and solver with a voltage profile of
 * the direction's signs, V(t) = v0 + slope t, from rest. */
static int run_test(const sim_request *base, dyn_model m, char_direction d, double v0,
                    double slope, double t_end, double rate, sim_result *out, sim_error *err)
{
    sim_request req;
    sim_request_init(&req);
    req.robot = base->robot;
    req.solver = base->solver;
    req.drive = base->drive;
    req.drive.mode = SIM_DRIVE_VOLTAGE;
    req.drive.twist = (torque_profile){.kind = TORQUE_CONSTANT};
    req.drive.voltage = (torque_profile){.kind = TORQUE_PIECEWISE_LINEAR};
    req.t_end = t_end;
    req.samples = (size_t)ceil(t_end * rate) + 1;
    int rc = torque_profile_alloc_knots(&req.drive.voltage, 2);
    if (rc == 0) {
        req.drive.voltage.t[0] = 0, req.drive.voltage.t[1] = t_end;
        for (int i = 0; i < 4; i++) {
            req.drive.voltage.values[0][i] = direction_signs[d][i] * v0;
            req.drive.voltage.values[1][i] = direction_signs[d][i] * (v0 + slope * t_end);
        }
        rc = sim_run(&req, m, out, err);
    } else if (err) {
        snprintf(err->message, sizeof err->message, "out of memory");
    }
    torque_profile_free(&req.drive.voltage);
    return rc;
}

static int options_ok(const char_options *o)
{
    const double v[5] = {o->ramp_rate, o->ramp_time, o->step_voltage, o->step_time, o->sample_rate};
    for (int i = 0; i < 5; i++)
        if (!isfinite(v[i]) || !(v[i] > 0.0))
            return 0;
    return 1;
}

int characterize_model(const sim_request *base, dyn_model model, const char_options *o,
                       char_result *out, sim_error *err)
{
    memset(out, 0, sizeof *out);
    if (base->drive.mode == SIM_DRIVE_TORQUES || !options_ok(o)) {
        if (err)
            snprintf(err->message, sizeof err->message,
                     "characterisation needs a drive with a motor and positive test settings");
        return -EINVAL;
    }
    for (int d = 0; d < CHAR_DIRECTION_COUNT; d++) {
        normal_eq ne = {0};
        for (int test = 0; test < 2; test++) {
            sim_result r;
            const int rc = test == 0 ? run_test(base, model, (char_direction)d, 0, o->ramp_rate,
                                                o->ramp_time, o->sample_rate, &r, err)
                                     : run_test(base, model, (char_direction)d, o->step_voltage, 0,
                                                o->step_time, o->sample_rate, &r, err);
            if (rc != 0)
                return rc;
            add_samples(&ne, &r, (char_direction)d);
            sim_result_free(&r);
        }
        if (solve_fit(&ne, &out->fit[d]) != 0) {
            if (err)
                snprintf(err->message, sizeof err->message,
                         "the %s tests give no fit (too few moving samples)", direction_names[d]);
            return -EINVAL;
        }
    }
    return 0;
}
