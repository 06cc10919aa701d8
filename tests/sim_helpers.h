/* sim_helpers.h - building requests and reading results in the C tests. */
#ifndef MECANUM_SIM_HELPERS_H
#define MECANUM_SIM_HELPERS_H

#include <math.h>
#include <stdio.h>
#include <stdlib.h>

#include "simulate.h"

static inline sim_request constant_request(double M1, double M2, double M3, double M4,
                                           double t_end, size_t samples, double rtol)
{
    sim_request r;
    sim_request_init(&r);
    r.torques.kind = TORQUE_CONSTANT;
    r.torques.constant[0] = M1, r.torques.constant[1] = M2;
    r.torques.constant[2] = M3, r.torques.constant[3] = M4;
    r.t_end = t_end;
    r.samples = samples;
    r.solver.rtol = rtol;
    r.solver.atol = rtol * 1e-3;
    return r;
}

/* Torques (102) on the paper's robot (101) from rest, the case of Figure 4
 * (the paper plots it to t_end = 10 s). */
static inline sim_request figure4_request(double t_end, size_t samples, double rtol)
{
    return constant_request(0.05, 0.25, -0.05, 0.20, t_end, samples, rtol);
}

/* FIRST's CIM (FR801-001) data sheet, as tabulated at
 * https://raw.githubusercontent.com/firstwiki/wiki/gh-pages/_tech/mechanical/motors/cim_motor.md
 * (12 V; stall 343.4 oz-in = 21.462 in-lb = 2.425 N m, 133 A; free 5310 rpm
 * = 556.06 rad/s, 2.7 A), behind a 10.71:1 gearbox. */
static inline motor_params cim(double efficiency)
{
    return (motor_params){.nominal_voltage = 12, .stall_torque = 2.425, .stall_current = 133,
                          .free_current = 2.7, .free_speed = 556.06, .gear_ratio = 10.71,
                          .efficiency = efficiency};
}

/* A team-sized robot (the presets' 50 kg body, 6 inch wheels). */
static inline robot_params team_robot(void)
{
    return (robot_params){.m0 = 50, .m1 = 1.0, .R = 0.0762, .rho = 0.26, .l = 0.27,
                          .J0 = 4.71, .J1 = 0.0029, .J2 = 0.00166};
}

/* max_j |v[j]|, 0 for n == 0: the scale tolerances are taken relative to. */
static inline double max_abs(const double *v, size_t n)
{
    double m = 0;
    for (size_t j = 0; j < n; j++)
        m = fmax(m, fabs(v[j]));
    return m;
}

/* Runs or aborts the test program: a failed solve is a broken test setup. */
static inline sim_result run_or_die(const sim_request *req, dyn_model m)
{
    sim_result res;
    sim_error err;
    int rc = sim_run(req, m, &res, &err);
    if (rc != 0) {
        fprintf(stderr, "sim_run(%s) failed: %d %s\n", dyn_model_name(m), rc, err.message);
        exit(1);
    }
    return res;
}

#define SERIES(res, s) sim_result_series(&(res), (s))

#endif
