/* internal.h: helpers shared by the runtime's files; not part of the public API. */
#ifndef DRM_INTERNAL_H
#define DRM_INTERNAL_H

#include <stddef.h>

int drm__dim_ok(int d);
int drm__all_finite(size_t count, const double *x);
int drm__rtol_ok(double rtol);
/* whether the byte ranges [a, a + na) and [b, b + nb) share a byte (empty ranges share none) */
int drm__overlap(const void *a, size_t na, const void *b, size_t nb);
/* the unchecked cores of drm_cholesky and drm_cholesky_solve, for callers that checked already */
int drm__cholesky(int n, const double *A, double *L);
int drm__cholesky_solve(int n, const double *L, int nrhs, double *B);
/* A x = r by Gaussian elimination with partial pivoting, for small dense systems: A (n x n,
 * column-major) is overwritten, x holds r on entry and the solution on DRM_OK; DRM_ERR_SINGULAR if
 * a pivot falls below 1e-13 of A's largest entry (no finiteness checks: the callers' inputs are) */
int drm__lu_solve(int n, double *A, double *x);
/* Euclidean norm of x (n), safe from overflow and underflow */
double drm__norm2(int n, const double *x);
/* one-sided Jacobi on G (r x c, column-major) in place: on DRM_OK its columns are orthogonal and
 * their norms are G's singular values; the rotations are accumulated in V (c x c) if not NULL */
int drm__jacobi(int r, int c, double *G, double *V);
/* number of s[i] > rtol * s[0] in a descending spectrum s (p) */
int drm__rank(int p, const double *s, double rtol);

/* a map spec's points, row counts and rows in range for the model (measures.c) */
struct drm_model;
struct drm_map_spec;
int drm__spec_ok(const struct drm_model *model, const struct drm_map_spec *s);

#endif
