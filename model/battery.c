/* battery.c - the bus solve of battery.h. */
#include "battery.h"

#include <errno.h>
#include <math.h>
#include <stddef.h>

int battery_validate(const battery_params *b, const char **bad)
{
    const char *name = NULL;
    if (!isfinite(b->nominal_voltage) || !(b->nominal_voltage > 0.0))
        name = "nominal_voltage";
    else if (!isfinite(b->resistance) || !(b->resistance >= 0.0))
        name = "resistance";
    else if (!isfinite(b->wiring_resistance) || !(b->wiring_resistance >= 0.0))
        name = "wiring_resistance";
    if (bad)
        *bad = name;
    return name ? -EINVAL : 0;
}

/* Round-off slack when a root sits on a breakpoint |u_i|: the supply
 * currents are continuous there, so either side's formula is right. */
#define BUS_SLACK 1e-12

/* The largest root of a V^2 + b V + c in [lo, hi] (a > 0), or NAN. */
static double largest_root_in(double a, double b, double c, double lo, double hi)
{
    const double D = b * b - 4.0 * a * c;
    if (!(D >= 0.0))
        return NAN;
    /* q has the sign of -b, so q / a and c / q lose no digits */
    const double q = -0.5 * (b + copysign(sqrt(D), b));
    const double r1 = q / a, r2 = q != 0.0 ? c / q : 0.0;
    const double big = fmax(r1, r2), small = fmin(r1, r2);
    const double lo_s = lo * (1.0 - BUS_SLACK), hi_s = hi * (1.0 + BUS_SLACK);
    if (big >= lo_s && big <= hi_s)
        return big;
    if (small >= lo_s && small <= hi_s)
        return small;
    return NAN;
}

/* The quadratic's coefficients (battery.h) with controller i at full duty
 * exactly when |u_i| >= hi. */
static void coefficients(double Vnom, double g, const double u[4], const double e[4], double hi,
                         double *a, double *b, double *c)
{
    *a = 1.0, *b = -Vnom, *c = 0.0;
    for (int i = 0; i < 4; i++) {
        if (u[i] == 0.0)
            continue; /* duty 0: no current either way */
        if (fabs(u[i]) >= hi) {
            *a += g;
            *b -= g * copysign(1.0, u[i]) * e[i];
        } else {
            *c += g * u[i] * (u[i] - e[i]);
        }
    }
}

/* V_bus: the largest root over the intervals between the |u_i|, from the
 * top; below the smallest, the linear circuit of full duties. */
static double bus_voltage(double Vnom, double g, const double u[4], const double e[4])
{
    double bp[4];
    int n = 0;
    for (int i = 0; i < 4; i++) {
        if (u[i] == 0.0)
            continue;
        double v = fabs(u[i]);
        int k = n++;
        for (; k > 0 && bp[k - 1] > v; k--)
            bp[k] = bp[k - 1];
        bp[k] = v;
    }
    double a, b, c;
    for (int k = n; k >= 1; k--) {
        const double lo = bp[k - 1], hi = k == n ? INFINITY : bp[k];
        if (!(hi > lo))
            continue;
        coefficients(Vnom, g, u, e, hi, &a, &b, &c);
        const double r = largest_root_in(a, b, c, lo, hi);
        if (!isnan(r))
            return r;
    }
    coefficients(Vnom, g, u, e, n ? bp[0] : INFINITY, &a, &b, &c);
    return -b / a; /* c = 0 here: every driven controller at full duty */
}

void battery_solve(const battery_params *bat, double R_motor, const double u[4], const double e[4],
                   battery_bus *out)
{
    const double Rb = bat->resistance + bat->wiring_resistance;
    const double V = Rb > 0.0 ? bus_voltage(bat->nominal_voltage, Rb / R_motor, u, e)
                              : bat->nominal_voltage;
    out->V_bus = V;
    out->I_bat = 0.0;
    for (int i = 0; i < 4; i++) {
        const double s = copysign(1.0, u[i]);
        if (V > 0.0 && fabs(u[i]) < V) {
            out->V[i] = u[i];
            out->I_bat += u[i] * (u[i] - e[i]) / (R_motor * V); /* duty u_i / V_bus */
        } else if (u[i] != 0.0) {
            out->V[i] = s * V;
            out->I_bat += s * (out->V[i] - e[i]) / R_motor; /* duty +-1 */
        } else {
            out->V[i] = 0.0;
        }
    }
}
