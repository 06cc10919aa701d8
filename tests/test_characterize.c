/*
 * test_characterize.c - the feedforward constants of model/characterize.h
 * against their closed forms (issue 27).
 *
 * Forward, on every wheel the same V: the four wheels share one speed w,
 * the body moves at v = R_w w (12), and the energy (29) and power give
 * (test_motors.c)  J_eff w' = M,  J_eff = ms R_w^2 / 4 + J1  (= A + C of
 * (39)).  The motor law M = eff G k_t (V - k_e G w) / R (motor.h) solved
 * for V, with w = v / R_w:
 *     V = (k_e G / R_w) v + (R J_eff / (eff G k_t R_w)) a,
 * so  kV = k_e G / R_w,  kA = R J_eff / (eff G k_t R_w),  kS = 0 (the motor
 * law has no static friction: a data sheet's free current is in k_e).
 * Strafe: the wheels turn +-w with v_eta = R_w w (12), the same energy and
 * power: the same constants.  Rotation: w_i = +-a omega / R_w (11),
 * J_rot w' = M with J_rot = J1 + Jc R_w^2 / (4 a^2) (T of (29) with
 * omega alone), so kV = k_e G a / R_w, kA = R J_rot a / (eff G k_t R_w).
 * These are pure translations and rotations, so all three models give the
 * same constants: (79) and (88) for the body, (73) and (75) for the wheels.
 *
 * The fit is exact but for the acceleration's central difference: for
 * these first-order responses its relative error is (h / tau)^2 / 6 =
 * 6e-6 at h = 1 ms, tau = 0.17 s (rotation's tau is shorter, 0.057 s:
 * 5e-5); with the solver's 1e-8 the constants must agree to 1e-4.
 */
#include <math.h>
#include <stdio.h>

#include "characterize.h"
#include "check.h"
#include "sim_helpers.h"

int main(void)
{
    sim_request base = constant_request(0, 0, 0, 0, 1, 2, 1e-8);
    base.robot = (robot_params){.m0 = 50, .m1 = 1.0, .R = 0.0762, .rho = 0.26, .l = 0.27,
                                .J0 = 4.71, .J1 = 0.0029, .J2 = 0.00166};
    base.drive.mode = SIM_DRIVE_VOLTAGE;
    base.drive.motor = (motor_params){.nominal_voltage = 12, .stall_torque = 2.425,
                                      .stall_current = 133, .free_current = 2.7,
                                      .free_speed = 556.06, .gear_ratio = 10.71, .efficiency = 0.9};
    const motor_params *p = &base.drive.motor;
    const robot_params *rb = &base.robot;
    const double R = p->nominal_voltage / p->stall_current, kt = p->stall_torque / p->stall_current;
    const double ke = (p->nominal_voltage - R * p->free_current) / p->free_speed, G = p->gear_ratio;
    const double ms = rb->m0 + 4 * rb->m1, a = rb->rho + rb->l, Rw = rb->R;
    /* Jc: the body's and wheels' inertia about the vertical through C (robot.h) */
    robot_coeffs c;
    CHECK(robot_coeffs_compute(rb, &c) == 0);
    const double J_eff = ms * Rw * Rw / 4 + rb->J1, J_rot = rb->J1 + c.Jc * Rw * Rw / (4 * a * a);
    const double want[CHAR_DIRECTION_COUNT][2] = {
        {ke * G / Rw, R * J_eff / (p->efficiency * G * kt * Rw)},
        {ke * G / Rw, R * J_eff / (p->efficiency * G * kt * Rw)},
        {ke * G * a / Rw, R * J_rot * a / (p->efficiency * G * kt * Rw)}};
    char_options o;
    char_options_default(&o);
    for (int m = 0; m < DYN_MODEL_COUNT; m++) {
        char_result res;
        sim_error err;
        int rc = characterize_model(&base, (dyn_model)m, &o, &res, &err);
        CHECK(rc == 0);
        if (rc != 0) {
            fprintf(stderr, "%s\n", err.message);
            continue;
        }
        for (int d = 0; d < CHAR_DIRECTION_COUNT; d++) {
            const char_fit *f = &res.fit[d];
            printf("%s %s: kS %.3g kV %.6g (%.6g) kA %.6g (%.6g) r2 %.9f n %zu\n",
                   dyn_model_name((dyn_model)m), char_direction_name((char_direction)d), f->kS,
                   f->kV, want[d][0], f->kA, want[d][1], f->r2, f->points);
            CHECK_NEAR(f->kV, want[d][0], 1e-4 * want[d][0]);
            CHECK_NEAR(f->kA, want[d][1], 1e-4 * want[d][1]);
            CHECK(fabs(f->kS) < 1e-4 * o.step_voltage);
            CHECK(f->r2 > 0.999999);
        }
    }
    sim_request_free(&base);
    return check_summary("test_characterize");
}
