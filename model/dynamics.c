/* dynamics.c - see dynamics.h for the equations. */
#include "dynamics.h"

#include <errno.h>
#include <math.h>
#include <string.h>

static const struct {
    const char *name, *description, *equations;
} models[DYN_MODEL_COUNT] = {
    [DYN_EXACT] = {"exact",
                   "Chaplygin's equations for the non-holonomic system with the exact "
                   "rolling constraints; 3 degrees of freedom.",
                   "(64)-(67) with constraints (12), (15)"},
    [DYN_APPROXIMATE] = {"approximate",
                         "Pseudoinverse constraints with Lagrange's equations of the second "
                         "kind, as common in robotics; linear, 4 degrees of freedom.",
                         "(36), (41)-(45)"},
    [DYN_APPROXIMATE_NONHOLONOMIC] = {"approximate_nonholonomic",
                                      "Pseudoinverse constraints with the non-holonomic terms "
                                      "kept (Chaplygin); body moves as in the exact model, "
                                      "wheels slip along (1,1,-1,-1).",
                                      "(36), (55)-(58)"},
};

const char *dyn_model_name(dyn_model m)
{
    return (unsigned)m < DYN_MODEL_COUNT ? models[m].name : NULL;
}

const char *dyn_model_description(dyn_model m)
{
    return (unsigned)m < DYN_MODEL_COUNT ? models[m].description : NULL;
}

const char *dyn_model_equations(dyn_model m)
{
    return (unsigned)m < DYN_MODEL_COUNT ? models[m].equations : NULL;
}

int dyn_model_parse(const char *name, dyn_model *m)
{
    for (int i = 0; i < DYN_MODEL_COUNT; i++) {
        if (strcmp(name, models[i].name) == 0) {
            *m = (dyn_model)i;
            return 0;
        }
    }
    return -EINVAL;
}

int dyn_wheel_count(dyn_model m)
{
    return m == DYN_EXACT ? 3 : 4;
}

int dyn_state_size(dyn_model m)
{
    return 3 + dyn_wheel_count(m) + 1;
}

int dyn_work_index(dyn_model m)
{
    return 3 + dyn_wheel_count(m);
}

void dyn_wheel_speeds(dyn_model m, const double *y, double w[4])
{
    w[0] = y[3];
    w[1] = y[4];
    w[2] = y[5];
    w[3] = m == DYN_EXACT ? y[3] + y[4] - y[5] : y[6];
}

void dyn_body_velocity(dyn_model m, const robot_coeffs *c, const double w[4], double v[3])
{
    const double R = c->R, a = c->a;
    if (m == DYN_EXACT) { /* (12) */
        v[0] = 0.5 * R * (w[0] + w[1]);
        v[1] = 0.5 * R * (w[2] - w[0]);
        v[2] = 0.5 * R / a * (w[1] - w[2]);
    } else { /* (36) */
        v[0] = 0.25 * R * (w[0] + w[1] + w[2] + w[3]);
        v[1] = 0.25 * R * (-w[0] + w[1] + w[2] - w[3]);
        v[2] = 0.25 * R / a * (-w[0] + w[1] - w[2] + w[3]);
    }
}

void dyn_wheels_from_body(const robot_coeffs *c, const double v[3], double w[4])
{
    const double aw = c->a * v[2];
    w[0] = (v[0] - v[1] - aw) / c->R; /* (11) */
    w[1] = (v[0] + v[1] + aw) / c->R;
    w[2] = (v[0] + v[1] - aw) / c->R;
    w[3] = (v[0] - v[1] + aw) / c->R;
}

double dyn_kinetic_energy(const robot_coeffs *c, const double v[3], const double w[4])
{
    double ww = w[0] * w[0] + w[1] * w[1] + w[2] * w[2] + w[3] * w[3];
    return 0.5 * (c->ms * (v[0] * v[0] + v[1] * v[1]) + c->Jc * v[2] * v[2] + c->J1 * ww);
}

/* (65): exact wheel accelerations for w1, w2, w3. */
static void accel_exact(const robot_coeffs *c, const double M[4], const double *w, double *dw)
{
    const double w1 = w[0], w2 = w[1], w3 = w[2];
    const double d = w2 - w3, h = 0.5 * (c->A2 - c->C2);
    dw[0] = c->k2 * (w2 + w3) * d + c->A2 * M[0] - h * (M[1] - M[2]) + c->C2 * M[3];
    dw[1] = c->k2 * (w3 - 2.0 * w1 - w2) * d + c->A2 * M[1] - h * (M[0] - M[3]) + c->C2 * M[2];
    dw[2] = c->k2 * (w3 - 2.0 * w1 - w2) * d + c->A2 * M[2] + h * (M[0] - M[3]) + c->C2 * M[1];
}

/* (42): the torque part shared by (42) and (56). */
static void accel_pseudo_linear(const robot_coeffs *c, const double M[4], double *dw)
{
    dw[0] = c->A1 * M[0] + c->B1 * (M[1] - M[2]) - c->C1 * M[3];
    dw[1] = c->A1 * M[1] + c->B1 * (M[0] - M[3]) - c->C1 * M[2];
    dw[2] = c->A1 * M[2] + c->B1 * (M[3] - M[0]) - c->C1 * M[1];
    dw[3] = c->A1 * M[3] + c->B1 * (M[2] - M[1]) - c->C1 * M[0];
}

/* (56): (42) plus the non-holonomic terms. */
static void accel_pseudo_nonholonomic(const robot_coeffs *c, const double M[4], const double *w,
                                      double *dw)
{
    accel_pseudo_linear(c, M, dw);
    const double s = -w[0] + w[1] - w[2] + w[3]; /* 4a/R * omega, (58) */
    const double p23 = c->k1 * (w[1] + w[2]) * s;
    const double p14 = c->k1 * (w[0] + w[3]) * (-s);
    dw[0] += p23;
    dw[1] += p14;
    dw[2] += p14;
    dw[3] += p23;
}

void dyn_rhs(dyn_model m, const robot_coeffs *c, const double M[4], const double *y,
             double *ydot)
{
    double w[4], v[3];
    dyn_wheel_speeds(m, y, w);
    dyn_body_velocity(m, c, w, v);
    const double cp = cos(y[2]), sp = sin(y[2]);
    ydot[0] = v[0] * cp - v[1] * sp; /* (14) */
    ydot[1] = v[0] * sp + v[1] * cp;
    ydot[2] = v[2];
    switch (m) {
    case DYN_EXACT:
        accel_exact(c, M, w, ydot + 3);
        break;
    case DYN_APPROXIMATE:
        accel_pseudo_linear(c, M, ydot + 3);
        break;
    case DYN_APPROXIMATE_NONHOLONOMIC:
    default:
        accel_pseudo_nonholonomic(c, M, w, ydot + 3);
        break;
    }
    ydot[dyn_work_index(m)] = M[0] * w[0] + M[1] * w[1] + M[2] * w[2] + M[3] * w[3];
}
