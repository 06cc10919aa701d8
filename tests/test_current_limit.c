/*
 * test_current_limit.c - the controllers' current limits (simulate.h,
 * battery.h; issue 27) against closed forms.
 *
 *  1. Stator limit L below the stall current, straight translation at a
 *     constant V from rest.  test_motors.c's reduction J_eff w' = eff G k_t I
 *     (J_eff = ms R^2/4 + J1, every model) with I held at L gives a steady
 *     acceleration, then the unlimited motor's exponential:
 *         w(t) = alpha t,                         t <= t1,
 *         alpha = eff G k_t L / J_eff,
 *         t1 = w1 / alpha,  w1 = (V - R L) / (k_e G)   (where (V - e)/R = L)
 *         w(t) = w_ss + (w1 - w_ss) exp(-(t - t1) / tau),  t >= t1,
 *     with w_ss, tau as in test_motors.c.  |I_i| <= L at every sample, and
 *     current_limited is 1 before t1, 0 after.
 *  2. Supply limit L with a battery, translation at full duty from rest:
 *     while limited each controller draws L, so I_bat = 4 L and
 *         V_bus = V_nom - 4 R_b L     exactly, a constant;
 *     at w = 0 the motor's V_i^2 = L R V_bus (V_i I_i = L V_bus, I_i = V_i/R),
 *     so the starting torque is M = eff G k_t sqrt(L V_bus / R).  The draw
 *     V_i I_i / V_bus never exceeds L, and the energy passes through:
 *     battery_energy - battery_loss = electrical_energy.
 *  3. Command mode with a battery and a stator limit: |I_i| <= L in every
 *     model while the PI saturates.
 */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "check.h"
#include "motor.h"
#include "sim_helpers.h"

static sim_request limited_request(motor_params m, double V, double t_end, size_t samples)
{
    sim_request r = constant_request(0, 0, 0, 0, t_end, samples, 1e-10);
    r.robot = team_robot();
    r.drive.mode = SIM_DRIVE_VOLTAGE;
    r.drive.motor = m;
    r.drive.voltage.kind = TORQUE_CONSTANT;
    for (int i = 0; i < 4; i++)
        r.drive.voltage.constant[i] = V;
    return r;
}

static void stator_limit_closed_form(void)
{
    const double V = 12, eff = 0.9, L = 60;
    const motor_params p = cim(eff);
    const robot_params rb = team_robot();
    const double R = p.nominal_voltage / p.stall_current, kt = p.stall_torque / p.stall_current;
    const double ke = (p.nominal_voltage - R * p.free_current) / p.free_speed, G = p.gear_ratio;
    const double J_eff = (rb.m0 + 4 * rb.m1) * rb.R * rb.R / 4 + rb.J1;
    const double alpha = eff * G * kt * L / J_eff, w1 = (V - R * L) / (ke * G), t1 = w1 / alpha;
    const double w_ss = V / (ke * G), tau = J_eff * R / (eff * G * G * kt * ke);
    for (int m = 0; m < DYN_MODEL_COUNT; m++) {
        sim_request req = limited_request(p, V, t1 + 6 * tau, 301);
        req.drive.stator_limit = L;
        sim_result res = run_or_die(&req, (dyn_model)m);
        const double *t = SERIES(res, SIM_T);
        double err = 0, over = 0;
        int flag_wrong = 0;
        for (size_t j = 0; j < res.samples; j++) {
            const double want = t[j] <= t1 ? alpha * t[j]
                                            : w_ss + (w1 - w_ss) * exp(-(t[j] - t1) / tau);
            for (int i = 0; i < 4; i++) {
                err = fmax(err, fabs(SERIES(res, (sim_series)(SIM_W1 + i))[j] - want));
                over = fmax(over, fabs(SERIES(res, (sim_series)(SIM_I1 + i))[j]) - L);
                const double flag = SERIES(res, (sim_series)(SIM_LIMITED1 + i))[j];
                /* the flag away from t1, where round-off may decide it */
                if (fabs(t[j] - t1) > 1e-6 && flag != (t[j] < t1 ? 1.0 : 0.0))
                    flag_wrong++;
            }
        }
        /* rtol 1e-10 on ~50 rad/s: 1e-7 relative leaves 1000x for the
         * global error, also across the kink in w'' at t1 */
        CHECK(err <= 1e-7 * w_ss);
        CHECK(over <= 1e-9 * L); /* the clamp is exact: round-off only */
        CHECK(flag_wrong == 0);
        sim_result_free(&res);
        sim_request_free(&req);
    }
}

static void supply_limit_with_battery(void)
{
    const double L = 40, eff = 0.9;
    const battery_params b = {12, 0.02, 0.01};
    const double Rb = 0.03, R = 12.0 / 133.0, Vbus = 12 - 4 * Rb * L;
    const motor_params p = cim(eff);
    for (int m = 0; m < DYN_MODEL_COUNT; m++) {
        sim_request req = limited_request(p, 14, 2.0, 201);
        req.drive.has_battery = 1;
        req.drive.battery = b;
        req.drive.supply_limit = L;
        sim_result res = run_or_die(&req, (dyn_model)m);
        const double *vb = SERIES(res, SIM_V_BUS);
        double bus_err = 0, over = 0, through = 0;
        int limited_samples = 0;
        for (size_t j = 0; j < res.samples; j++) {
            int all = 1;
            for (int i = 0; i < 4; i++) {
                const double Vi = SERIES(res, (sim_series)(SIM_V1 + i))[j];
                const double Ii = SERIES(res, (sim_series)(SIM_I1 + i))[j];
                over = fmax(over, Vi * Ii / vb[j] - L);
                all &= SERIES(res, (sim_series)(SIM_LIMITED1 + i))[j] == 1.0;
            }
            if (all) {
                limited_samples++;
                bus_err = fmax(bus_err, fabs(vb[j] - Vbus));
            }
            through = fmax(through, fabs(SERIES(res, SIM_BATTERY_ENERGY)[j] -
                                         SERIES(res, SIM_BATTERY_LOSS)[j] -
                                         SERIES(res, SIM_ELECTRICAL_ENERGY)[j]));
        }
        CHECK(limited_samples >= 10); /* the limit held for a while from rest */
        CHECK(bus_err <= 1e-12 * 12);  /* a closed form of a few operations */
        CHECK(over <= 1e-10 * L);
        /* three integrals at rtol 1e-10: 1e-7 of the energy leaves 1000x */
        CHECK(through <= 1e-7 * max_abs(SERIES(res, SIM_BATTERY_ENERGY), res.samples));
        const double M0 = eff * p.gear_ratio * (p.stall_torque / p.stall_current) * sqrt(L * Vbus / R);
        CHECK_NEAR(SERIES(res, SIM_M1)[0], M0, 1e-12 * M0);
        /* at the end the wheels are fast and draw less than L: no limit */
        CHECK(SERIES(res, SIM_LIMITED1)[res.samples - 1] == 0.0);
        sim_result_free(&res);
        sim_request_free(&req);
    }
}

static void stator_limit_in_command_mode(void)
{
    const double L = 40;
    for (int m = 0; m < DYN_MODEL_COUNT; m++) {
        sim_request req = limited_request(cim(1), 0, 2.0, 401);
        req.drive.mode = SIM_DRIVE_COMMAND;
        req.drive.twist.kind = TORQUE_CONSTANT;
        req.drive.twist.constant[0] = 2.5, req.drive.twist.constant[1] = -1;
        req.drive.twist.constant[2] = 1.5;
        req.drive.controller = (sim_controller){.kp = 3, .ki = 30, .feedforward = 1};
        req.drive.has_battery = 1;
        req.drive.battery = (battery_params){12, 0.02, 0};
        req.drive.stator_limit = L;
        sim_result res = run_or_die(&req, (dyn_model)m);
        double over = -INFINITY, active = 0;
        for (size_t j = 0; j < res.samples; j++)
            for (int i = 0; i < 4; i++) {
                over = fmax(over, fabs(SERIES(res, (sim_series)(SIM_I1 + i))[j]) - L);
                active += SERIES(res, (sim_series)(SIM_LIMITED1 + i))[j];
            }
        CHECK(over <= 1e-9 * L);
        CHECK(active > 0); /* the limit did act */
        sim_result_free(&res);
        sim_request_free(&req);
    }
}

int main(void)
{
    stator_limit_closed_form();
    supply_limit_with_battery();
    stator_limit_in_command_mode();
    return check_summary("test_current_limit");
}
