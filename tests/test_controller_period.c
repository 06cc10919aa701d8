/*
 * test_controller_period.c - the discrete PI with zero-order hold
 * (drive.command.controller.period, simulate.h; issue 27).
 *
 * In straight translation the four wheels share one speed w and
 * J_eff w' = c (V - k_e G w), c = eff G k_t / R, J_eff = ms R^2/4 + J1
 * (test_motors.c), in every model.
 *
 *  1. Held voltage: with an ideal supply and no limit, V_i is the same at
 *     every sample of [t_k, t_k+1), and a sample at t_k shows the new value.
 *  2. The discrete loop in closed form.  Over one period with V held, the
 *     motor law integrates exactly:
 *         w(t_k + T) = w_inf + (w_k - w_inf) a,   a = exp(-T / tau),
 *         w_inf = V_k / (k_e G),  tau = J_eff / (c k_e G).
 *     With feedforward and ki = 0, V_k = k_e G w_ref + kp (w_ref - w_k), so
 *     the error eps = w - w_ref obeys  eps_k+1 = p eps_k,
 *         p = a - (kp / (k_e G)) (1 - a).
 *     For kp = 3.5 and T = 20 ms, p = -0.87: the error changes sign every
 *     period (a 25 Hz oscillation), while the continuous loop with the same
 *     kp is first order, eps(t) = eps_0 exp(-t (1 + kp/(k_e G)) / tau),
 *     and never changes sign.  All three models follow this (translation
 *     excites none of their differences).
 *  3. Approach to the continuous loop.  With delta = w_d - w_c, the
 *     difference of the discrete and continuous runs, and the saturating
 *     controller law U(w) = sat(ff + kp (w_ref - w)) (decreasing in w):
 *         J_eff delta' = c (r(t) - (k_e G + kappa(t)) delta),  kappa >= 0,
 *         r(t) = U(w_d(t_k)) - U(w_d(t)),  |r| <= kp T max|w_d'|,
 *     so  |delta| <= kp T max|w_d'| / (k_e G),  max|w_d'| = max|M| / J_eff
 *     (the discrete run's own torque series).  The test checks this bound at
 *     T = 2 ms and 1 ms (tau / 80 and tau / 160), and that the error falls
 *     about in proportion to T (first order, as a zero-order hold is).
 */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "check.h"
#include "sim_helpers.h"

static sim_request forward_request(double v_cmd, double v0, double kp, double ki, double period,
                                   double t_end, size_t samples)
{
    sim_request r = constant_request(0, 0, 0, 0, t_end, samples, 1e-10);
    r.robot = team_robot();
    r.drive.mode = SIM_DRIVE_COMMAND;
    r.drive.motor = cim(1);
    r.drive.twist.kind = TORQUE_CONSTANT;
    r.drive.twist.constant[0] = v_cmd;
    r.drive.controller = (sim_controller){.kp = kp, .ki = ki, .feedforward = 1, .period = period};
    r.drive.battery_voltage = 12;
    r.initial.v_xi = v0;
    return r;
}

/* 1: a twist with rotation, so the four voltages differ and change. */
static void voltage_is_held(void)
{
    const double T = 0.02;
    for (int m = 0; m < DYN_MODEL_COUNT; m++) {
        sim_request req = forward_request(1.0, 0, 2, 20, T, 40 * T, 401);
        req.drive.twist.constant[1] = 0.5, req.drive.twist.constant[2] = 1.0;
        sim_result res = run_or_die(&req, (dyn_model)m);
        int unheld = 0, changes = 0;
        for (int i = 0; i < 4; i++) {
            const double *V = SERIES(res, (sim_series)(SIM_V1 + i));
            for (size_t j = 0; j + 1 < res.samples; j++) {
                if ((j + 1) % 10 != 0)
                    unheld += V[j + 1] != V[j]; /* same period: bit for bit */
                else
                    changes += V[j + 1] != V[j];
            }
        }
        CHECK(unheld == 0);
        CHECK(changes > 100); /* of 4 x 40 updates, most change the voltage */
        sim_result_free(&res);
        sim_request_free(&req);
    }
}

/* 2: eps_k = eps_0 p^k, and the continuous loop's first-order decay. */
static void discrete_loop_closed_form(void)
{
    const motor_params mp = cim(1);
    const robot_params rb = team_robot();
    const double R = mp.nominal_voltage / mp.stall_current, kt = mp.stall_torque / mp.stall_current;
    const double ke = (mp.nominal_voltage - R * mp.free_current) / mp.free_speed, G = mp.gear_ratio;
    const double J = (rb.m0 + 4 * rb.m1) * rb.R * rb.R / 4 + rb.J1, c = G * kt / R;
    const double T = 0.02, kp = 3.5, tau = J / (c * ke * G), a = exp(-T / tau);
    const double p = a - kp / (ke * G) * (1 - a);
    const double v0 = 0.25, v = 0.3, wref = v / rb.R, eps0 = (v0 - v) / rb.R;
    CHECK(p < -0.8 && p > -0.9);
    for (int m = 0; m < DYN_MODEL_COUNT; m++) {
        sim_request req = forward_request(v, v0, kp, 0, T, 40 * T, 401);
        sim_result res = run_or_die(&req, (dyn_model)m);
        double err = 0;
        for (int k = 0; k <= 40; k++)
            err = fmax(err, fabs(SERIES(res, SIM_W2)[10 * k] - (wref + eps0 * pow(p, k))));
        /* rtol 1e-10 on ~4 rad/s: 1e-9 absolute leaves a factor > 1000 */
        CHECK(err <= 1e-9 * 4);
        CHECK((SERIES(res, SIM_W1)[10] - wref) * (SERIES(res, SIM_W1)[20] - wref) < 0);
        sim_result_free(&res);
        sim_request_free(&req);

        req = forward_request(v, v0, kp, 0, 0, 40 * T, 401);
        res = run_or_die(&req, (dyn_model)m);
        double cerr = 0;
        int sign_changes = 0;
        for (size_t j = 0; j < res.samples; j++) {
            const double e = SERIES(res, SIM_W1)[j] - wref, t = SERIES(res, SIM_T)[j];
            cerr = fmax(cerr, fabs(e - eps0 * exp(-t * (1 + kp / (ke * G)) / tau)));
            /* while the decay is above the solver's error (~1e-9 rad/s) */
            if (fabs(eps0) * exp(-t * (1 + kp / (ke * G)) / tau) > 1e-6)
                sign_changes += e * eps0 <= 0;
        }
        CHECK(cerr <= 1e-9 * 4);
        CHECK(sign_changes == 0);
        sim_result_free(&res);
        sim_request_free(&req);
    }
}

/* max |w1_d - w1_c| over the samples, and the bound of 3 for the run d. */
static void gap_and_bound(const sim_result *d, const sim_result *cont, double kp, double T,
                          double *gap, double *bound)
{
    const robot_params rb = team_robot();
    const motor_params mp = cim(1);
    const double R = mp.nominal_voltage / mp.stall_current;
    const double ke = (mp.nominal_voltage - R * mp.free_current) / mp.free_speed;
    const double J = (rb.m0 + 4 * rb.m1) * rb.R * rb.R / 4 + rb.J1;
    *gap = 0;
    for (size_t j = 0; j < d->samples; j++)
        *gap = fmax(*gap, fabs(sim_result_series(d, SIM_W1)[j] - sim_result_series(cont, SIM_W1)[j]));
    *bound = kp * T * max_abs(sim_result_series(d, SIM_M1), d->samples) / J / (ke * mp.gear_ratio);
}

static void approaches_continuous(void)
{
    const double kp = 1.0, ki = 0.0;
    for (int m = 0; m < DYN_MODEL_COUNT; m++) {
        sim_request rc = forward_request(1.5, 0, kp, ki, 0, 1.0, 1001);
        sim_result cont = run_or_die(&rc, (dyn_model)m);
        double gap[2], bound[2];
        for (int k = 0; k < 2; k++) {
            const double T = 0.002 / (1 + k);
            sim_request rd = forward_request(1.5, 0, kp, ki, T, 1.0, 1001);
            sim_result d = run_or_die(&rd, (dyn_model)m);
            gap_and_bound(&d, &cont, kp, T, &gap[k], &bound[k]);
            CHECK(gap[k] <= bound[k]);
            CHECK(gap[k] > 0);
            sim_result_free(&d);
            sim_request_free(&rd);
        }
        if (m == 0)
            printf("T = 2 ms: gap %.3g rad/s (bound %.3g); 1 ms: %.3g (bound %.3g)\n", gap[0],
                   bound[0], gap[1], bound[1]);
        /* first order: halving T halves the gap, within the variation of the
         * hold's phase against the saturation's end */
        CHECK(gap[0] / gap[1] > 1.6 && gap[0] / gap[1] < 2.4);
        sim_result_free(&cont);
        sim_request_free(&rc);
    }
}

int main(void)
{
    voltage_is_held();
    discrete_loop_closed_form();
    approaches_continuous();
    return check_summary("test_controller_period");
}
