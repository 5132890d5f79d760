/* internal.h: helpers shared by the runtime's files; not part of the public API. */
#ifndef DRM_INTERNAL_H
#define DRM_INTERNAL_H

#include <stddef.h>

int drm__dim_ok(int d);
int drm__all_finite(size_t count, const double *x);
int drm__rtol_ok(double rtol);
/* the unchecked cores of drm_cholesky and drm_cholesky_solve, for callers that checked already */
int drm__cholesky(int n, const double *A, double *L);
int drm__cholesky_solve(int n, const double *L, int nrhs, double *B);
/* Euclidean norm of x (n), safe from overflow and underflow */
double drm__norm2(int n, const double *x);
/* one-sided Jacobi on G (r x c, column-major) in place: on DRM_OK its columns are orthogonal and
 * their norms are G's singular values; the rotations are accumulated in V (c x c) if not NULL */
int drm__jacobi(int r, int c, double *G, double *V);
/* number of s[i] > rtol * s[0] in a descending spectrum s (p) */
int drm__rank(int p, const double *s, double rtol);

#endif
