/*
 * test_field_frame.c - field-relative commands (drive.command.frame,
 * simulate.h; issue 27).
 *
 * A constant field-frame twist (v_x, v_y, omega) asks the robot to spin
 * while its centre of mass runs along the straight line r(t) = r0 + (v_x,
 * v_y) t.  The commanded pose is that line exactly: x_cmd = v_x t,
 * y_cmd = v_y t, psi_cmd = omega t (closed form).  The robot, steered by
 * the PI through the heading the model computes, must stay near the line
 * (the cross-track distance from it, not the along-track lag), while the same twist
 * in the body frame drives a circle of radius |v| / omega: that run's
 * cross-track distance reaches the circle's diameter's order, 2|v|/omega.
 * The PI's error falls like 1/kp (test_motors.c), so the cross-track
 * distance at kp = 5 and at kp = 10 must fall by about half: it is the
 * controller's lag, not a drift of the frame.
 */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "check.h"
#include "sim_helpers.h"

static sim_request field_request(int field, double kp)
{
    sim_request r = constant_request(0, 0, 0, 0, 4.0, 401, 1e-9);
    r.robot = (robot_params){.m0 = 50, .m1 = 1.0, .R = 0.0762, .rho = 0.26, .l = 0.27,
                             .J0 = 4.71, .J1 = 0.0029, .J2 = 0.00166};
    r.drive.mode = SIM_DRIVE_COMMAND;
    r.drive.motor = (motor_params){.nominal_voltage = 12, .stall_torque = 2.425,
                                   .stall_current = 133, .free_current = 2.7,
                                   .free_speed = 556.06, .gear_ratio = 10.71, .efficiency = 1};
    r.drive.twist.kind = TORQUE_CONSTANT;
    r.drive.twist.constant[0] = 1.0, r.drive.twist.constant[1] = 0.5;
    r.drive.twist.constant[2] = 1.5;
    r.drive.controller = (sim_controller){.kp = kp, .ki = 10 * kp, .feedforward = 1};
    r.drive.battery_voltage = 12;
    r.drive.field_frame = field;
    /* already moving as commanded at t = 0 (body axes = field axes at psi 0) */
    r.initial.v_xi = 1.0, r.initial.v_eta = 0.5, r.initial.omega = 1.5;
    return r;
}

/* max over the run of the distance from the line through 0 along (1, 0.5) */
static double cross_track(const sim_result *r)
{
    const double *x = sim_result_series(r, SIM_X), *y = sim_result_series(r, SIM_Y);
    double d = 0;
    for (size_t j = 0; j < r->samples; j++)
        d = fmax(d, fabs(-0.5 * x[j] + 1.0 * y[j]) / sqrt(1.25));
    return d;
}

int main(void)
{
    for (int m = 0; m < DYN_MODEL_COUNT; m++) {
        sim_request req = field_request(1, 5);
        sim_result res = run_or_die(&req, (dyn_model)m);
        double cmd = 0;
        for (size_t j = 0; j < res.samples; j++) {
            const double t = SERIES(res, SIM_T)[j];
            cmd = fmax(cmd, fabs(SERIES(res, SIM_X_CMD)[j] - 1.0 * t) +
                                fabs(SERIES(res, SIM_Y_CMD)[j] - 0.5 * t) +
                                fabs(SERIES(res, SIM_PSI_CMD)[j] - 1.5 * t));
        }
        CHECK(cmd <= 1e-7); /* rtol 1e-9 on values up to 6 */
        const double d5 = cross_track(&res);
        sim_result_free(&res);
        sim_request_free(&req);

        req = field_request(1, 10);
        res = run_or_die(&req, (dyn_model)m);
        const double d10 = cross_track(&res);
        sim_result_free(&res);
        sim_request_free(&req);

        req = field_request(0, 5);
        res = run_or_die(&req, (dyn_model)m);
        const double body = cross_track(&res);
        sim_result_free(&res);
        sim_request_free(&req);
        printf("%s: cross-track %.3g m (kp 5), %.3g m (kp 10); body frame %.3g m\n",
               dyn_model_name((dyn_model)m), d5, d10, body);
        /* the body frame's circle: radius |v|/omega = 0.745 m */
        CHECK(body > 0.5 * 2 * sqrt(1.25) / 1.5);
        CHECK(d5 < 0.05 * body);
        CHECK(d10 < 0.7 * d5 && d10 > 0.3 * d5);
    }
    return check_summary("test_field_frame");
}
