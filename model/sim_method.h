/*
 * sim_method.h - the solvers a simulation may name (simulate.h says which
 * one "auto" picks; integrator.h drives them).  Its own header so that the
 * integrator, below the driver, needs nothing of simulate.h.
 */
#ifndef MECANUM_SIM_METHOD_H
#define MECANUM_SIM_METHOD_H

typedef enum sim_method {
    SIM_ADAMS = 0,
    SIM_BDF,
    SIM_ERK,      /* Verner 6(5) */
    SIM_VERNER87, /* Verner 8(7) */
    SIM_AUTO,     /* resolved by sim_method_resolve before the solve */
    SIM_METHOD_COUNT
} sim_method;
/* Request name ("adams", "bdf", "erk", "verner87", "auto"); NULL if invalid. */
const char *sim_method_name(sim_method m);
/* Returns 0 and sets *m, or -EINVAL for an unknown name. */
int sim_method_parse(const char *name, sim_method *m);

#endif
