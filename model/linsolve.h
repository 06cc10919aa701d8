/*
 * linsolve.h - dense Gaussian elimination with partial pivoting for the
 * small (n <= 8) systems of the Lagrange-multiplier formulation.
 */
#ifndef MECANUM_LINSOLVE_H
#define MECANUM_LINSOLVE_H

#ifdef __cplusplus
extern "C" {
#endif

#define LINSOLVE_MAX_N 8

/*
 * Solves a x = b in place: a is n x n row-major (destroyed), b becomes x.
 * Returns 0, -EINVAL if n is out of range, or -EDOM if a is singular to
 * working precision.
 */
int linsolve_dense(int n, double *a, double *b);

#ifdef __cplusplus
}
#endif
#endif
