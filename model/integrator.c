/* integrator.c - see integrator.h. */
#include "integrator.h"

#include <errno.h>
#include <stdio.h>
#include <stdlib.h>

#include <arkode/arkode_erkstep.h>
#include <cvode/cvode.h>
#include <sunlinsol/sunlinsol_dense.h>
#include <sunmatrix/sunmatrix_dense.h>
#include <sunnonlinsol/sunnonlinsol_fixedpoint.h>

struct integrator {
    sim_method method;
    void *mem;
    integrator_rhs rhs;
    SUNMatrix A;
    SUNLinearSolver LS;
    SUNNonlinearSolver NLS;
    char message[200];
};

static void on_error(int code, const char *module, const char *function, char *msg, void *user)
{
    (void)code, (void)module, (void)function;
    integrator *it = user;
    snprintf(it->message, sizeof it->message, "%s", msg);
}

#define CHECK(call)                                                                            \
    do {                                                                                       \
        int flag_ = (call);                                                                    \
        if (flag_ < 0) {                                                                       \
            snprintf(message, message_size, "solver setup failed: %s returned %d", #call, flag_); \
            goto fail;                                                                         \
        }                                                                                      \
    } while (0)

int integrator_create(sim_method method, SUNContext ctx, N_Vector y0, double t0,
                      integrator_rhs rhs, void *user, double rtol, double atol, double hmax,
                      integrator **out, char *message, size_t message_size)
{
    *out = NULL;
    integrator *it = calloc(1, sizeof *it);
    if (!it)
        return -ENOMEM;
    it->method = method;
    it->rhs = rhs;
    if (method == SIM_ERK) {
        it->mem = ERKStepCreate(rhs, t0, y0, ctx);
        if (!it->mem)
            goto nomem;
        CHECK(ERKStepSetTableNum(it->mem, ARKODE_VERNER_8_5_6));
        CHECK(ERKStepSetUserData(it->mem, user));
        CHECK(ERKStepSetErrHandlerFn(it->mem, on_error, it));
        CHECK(ERKStepSStolerances(it->mem, rtol, atol));
        if (hmax > 0)
            CHECK(ERKStepSetMaxStep(it->mem, hmax));
    } else {
        it->mem = CVodeCreate(method == SIM_BDF ? CV_BDF : CV_ADAMS, ctx);
        if (!it->mem)
            goto nomem;
        CHECK(CVodeInit(it->mem, rhs, t0, y0));
        CHECK(CVodeSetUserData(it->mem, user));
        CHECK(CVodeSetErrHandlerFn(it->mem, on_error, it));
        CHECK(CVodeSStolerances(it->mem, rtol, atol));
        if (hmax > 0)
            CHECK(CVodeSetMaxStep(it->mem, hmax));
        if (method == SIM_BDF) {
            const sunindextype n = N_VGetLength(y0);
            it->A = SUNDenseMatrix(n, n, ctx);
            it->LS = it->A ? SUNLinSol_Dense(y0, it->A, ctx) : NULL;
            if (!it->LS)
                goto nomem;
            CHECK(CVodeSetLinearSolver(it->mem, it->LS, it->A));
        } else {
            it->NLS = SUNNonlinSol_FixedPoint(y0, 0, ctx);
            if (!it->NLS)
                goto nomem;
            CHECK(CVodeSetNonlinearSolver(it->mem, it->NLS));
        }
    }
    *out = it;
    return 0;
nomem:
    snprintf(message, message_size, "cannot allocate the integrator");
    integrator_free(it);
    return -ENOMEM;
fail:
    integrator_free(it);
    return -EDOM;
}
#undef CHECK

int integrator_reinit(integrator *it, double t0, N_Vector y0)
{
    int rc = it->method == SIM_ERK ? ERKStepReInit(it->mem, it->rhs, t0, y0)
                                   : CVodeReInit(it->mem, t0, y0);
    return rc < 0 ? -EDOM : 0;
}

int integrator_set_stop_time(integrator *it, double tstop)
{
    int rc = it->method == SIM_ERK ? ERKStepSetStopTime(it->mem, tstop)
                                   : CVodeSetStopTime(it->mem, tstop);
    return rc < 0 ? -EDOM : 0;
}

int integrator_set_max_steps(integrator *it, long steps)
{
    int rc = it->method == SIM_ERK ? ERKStepSetMaxNumSteps(it->mem, steps)
                                   : CVodeSetMaxNumSteps(it->mem, steps);
    return rc < 0 ? -EDOM : 0;
}

integrator_status integrator_advance(integrator *it, double tout, N_Vector y, double *t)
{
    realtype tret = *t;
    int flag;
    if (it->method == SIM_ERK) {
        flag = ERKStepEvolve(it->mem, tout, y, &tret, ARK_NORMAL);
        *t = tret;
        if (flag == ARK_TOO_MUCH_WORK)
            return INTEG_CHUNK;
        if (flag == ARK_TSTOP_RETURN)
            return INTEG_STOPPED;
    } else {
        flag = CVode(it->mem, tout, y, &tret, CV_NORMAL);
        *t = tret;
        if (flag == CV_TOO_MUCH_WORK)
            return INTEG_CHUNK;
        if (flag == CV_TSTOP_RETURN)
            return INTEG_STOPPED;
    }
    if (flag < 0) {
        if (!it->message[0])
            snprintf(it->message, sizeof it->message, "%s",
                     it->method == SIM_ERK ? ERKStepGetReturnFlagName(flag) : CVodeGetReturnFlagName(flag));
        return INTEG_FAILED;
    }
    return INTEG_REACHED;
}

void integrator_counters(integrator *it, long *steps, long *rhs_evals, long *error_test_fails,
                         long *nonlinear_fails)
{
    long v = 0;
    *steps = *rhs_evals = *error_test_fails = *nonlinear_fails = 0;
    if (it->method == SIM_ERK) {
        if (ERKStepGetNumSteps(it->mem, &v) == ARK_SUCCESS)
            *steps = v;
        if (ERKStepGetNumRhsEvals(it->mem, &v) == ARK_SUCCESS)
            *rhs_evals = v;
        if (ERKStepGetNumErrTestFails(it->mem, &v) == ARK_SUCCESS)
            *error_test_fails = v;
        return;
    }
    if (CVodeGetNumSteps(it->mem, &v) == CV_SUCCESS)
        *steps = v;
    if (CVodeGetNumRhsEvals(it->mem, &v) == CV_SUCCESS)
        *rhs_evals = v;
    if (CVodeGetNumErrTestFails(it->mem, &v) == CV_SUCCESS)
        *error_test_fails = v;
    if (CVodeGetNumNonlinSolvConvFails(it->mem, &v) == CV_SUCCESS)
        *nonlinear_fails = v;
}

const char *integrator_message(const integrator *it)
{
    return it->message;
}

void integrator_free(integrator *it)
{
    if (!it)
        return;
    if (it->method == SIM_ERK)
        ERKStepFree(&it->mem);
    else
        CVodeFree(&it->mem);
    SUNNonlinSolFree(it->NLS);
    SUNLinSolFree(it->LS);
    SUNMatDestroy(it->A);
    free(it);
}
