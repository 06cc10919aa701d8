/*
 * characterize.h - the feedforward constants a team would measure on the
 * model: WPILib SysId's procedure run on a simulation.
 *
 * For each direction (forward, strafe, rotation) the four motors get the
 * voltage pattern of that pure motion (the signs of the rolling constraints
 * (11): forward (1,1,1,1), strafe (-1,1,1,-1), rotation (-1,1,-1,1)) in two
 * tests from rest, as SysId runs them:
 *   quasi-static  V(t) = ramp_rate t        for ramp_time,
 *   dynamic       V(t) = step_voltage       for step_time,
 * sampled at sample_rate.  The measured velocity is the body's in that
 * direction (v_xi, v_eta in m/s; omega in rad/s), its acceleration the
 * central difference of the samples, the voltage the mean of s_i V_i that
 * reached the motors (after a battery's sag or a limit, as a controller's
 * log shows it).  Ordinary least squares over both tests' samples with
 * |v| above 1e-3 of the largest then gives
 *   V = kS sgn(v) + kV v + kA a.
 * The run uses the request's robot, motor, battery, current limits and
 * solver; its inputs (torques, voltage, command, friction, initial) are not.
 *
 * Thread safety: as sim_run.
 */
#ifndef MECANUM_CHARACTERIZE_H
#define MECANUM_CHARACTERIZE_H

#include <stddef.h>

#include "simulate.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef enum char_direction { CHAR_FORWARD = 0, CHAR_STRAFE, CHAR_ROTATION, CHAR_DIRECTION_COUNT } char_direction;

/* "forward", "strafe", "rotation"; NULL if out of range. */
const char *char_direction_name(char_direction d);

/* SysId's defaults: a 1 V/s quasi-static ramp and a 7 V dynamic step. */
typedef struct char_options {
    double ramp_rate, ramp_time, step_voltage, step_time; /* V/s, s, V, s */
    double sample_rate;                                    /* Hz */
} char_options;

void char_options_default(char_options *o);

typedef struct char_fit {
    double kS, kV, kA; /* V; V s/m (V s/rad); V s^2/m (V s^2/rad) */
    double r2;         /* the fit's coefficient of determination */
    size_t points;     /* samples fitted */
} char_fit;

typedef struct char_result {
    char_fit fit[CHAR_DIRECTION_COUNT];
} char_result;

/*
 * Runs the six tests of `model` on base's robot and drive (which must be a
 * voltage or command drive: its motor is needed) and fits them.  Returns 0,
 * -EINVAL (no motor, bad options, or a fit without enough points or a
 * singular system: err says which), or sim_run's errors.
 */
int characterize_model(const sim_request *base, dyn_model model, const char_options *o,
                       char_result *out, sim_error *err);

#ifdef __cplusplus
}
#endif
#endif
