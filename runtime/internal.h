/* internal.h: helpers shared by the runtime's files; not part of the public API. */
#ifndef DRM_INTERNAL_H
#define DRM_INTERNAL_H

#include <stddef.h>

#include "drm_model.h"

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
/* drm__jacobi's limit on sweeps (map_fixed.c's copy of it keeps the same) */
#define DRM__JACOBI_MAX_SWEEPS 80
/* number of s[i] > rtol * s[0] in a descending spectrum s (p) */
int drm__rank(int p, const double *s, double rtol);

/* a map spec's points, row counts and rows in range for the model (measures.c) */
struct drm_model;
struct drm_map_spec;
int drm__spec_ok(const struct drm_model *model, const struct drm_map_spec *s);

/* the map's measures at one configuration (measures.c), from M (n x n), Jj^T (n x m) and
 * Jn^T (n x k), all column-major: rmm, rank_rme, sv_rme (p = min(m, n)), then drmm, rank_drm,
 * sv_drm, each written as soon as it is known (ranks and sv may be NULL), as the map writes
 * configuration c. No input checks: the map checked the sizes and rtol, and its kernels' outputs
 * are finite. general = 1 takes the general path for every shape; general = 0 the fixed-size one
 * where the shape has it (drm__map_point_fixed), which gives the same doubles and statuses.
 * work: drm__map_point_work_size(n, m, k) doubles. */
size_t drm__map_point_work_size(int n, int m, int k);
int drm__map_point(int n, int m, int k, const double *M, const double *JjT, const double *JnT, double rtol,
                   int general, double *rmm, int *rank_rme, double *sv_rme, double *drmm, int *rank_drm,
                   double *sv_drm, double *work);
/* the shape the fixed-size path covers, and that path (map_fixed.c): n = 4, m = k = 2 */
/* configurations the fixed-size loop takes at a time: two hide most of the latency of one's
 * chains of divisions and square roots, and more gain nothing (bench-map); the packed path
 * (DRM__MAP_SSE2) takes exactly two, so it needs 2 here */
#define DRM__MAP_LANES 2
#define DRM__MAP_FIXED_SHAPE(n, m, k) ((n) == 4 && (m) == 2 && (k) == 2)
int drm__map_point_fixed(const double *M, const double *JjT, const double *JnT, double rtol, double *rmm,
                         int *rank_rme, double *sv_rme, double *drmm, int *rank_drm, double *sv_drm);
/* 1 where drm__map_fixed runs two configurations' common case packed into SSE2 registers
 * (map_fixed.c, lanes_run2): x86-64 (every such processor has SSE2) with GCC or Clang, whose vector
 * types take C's operators. Elsewhere, or with DRM_NO_SIMD defined, every pair takes the scalar
 * steps: the same doubles either way, and the tests build both (make ctest-nosimd). */
#if defined(__SSE2__) && defined(__GNUC__) && !defined(DRM_NO_SIMD)
#define DRM__MAP_SSE2 1
#else
#define DRM__MAP_SSE2 0
#endif
/* two problems of that shape as drm__map_fixed's loop takes a pair (for the tests): M[l], JjT[l],
 * JnT[l] (4 x 4, 4 x 2, 4 x 2), the outputs at index l (sv_*: 2 l, 2 l + 1) as lane l's
 * configuration writes them, st[l] its status. Returns 1 where the pair took the packed path
 * (lanes_run2), 0 where the scalar one. */
int drm__map_pair_fixed(const double *const *M, const double *const *JjT, const double *const *JnT, double rtol,
                        double *rmm, int *rank_rme, double *sv_rme, double *drmm, int *rank_drm, double *sv_drm,
                        int *st);
/* drm_reconfiguration_map's loop for that shape with the combined kernel kMJ (prepared: a, r),
 * two configurations at a time; the arguments as the map's (checked by it), work: at least
 * DRM__MAP_LANES (16 + 24 npoints + 16) doubles. Returns the first failure's status and sets *at to its
 * configuration (to count on success): the same outputs, statuses and *at as the general loop. */
int drm__map_fixed(const drm_model *model, drm_data *wk, const struct drm_map_spec *spec, int kMJ, drm_int a,
                   drm_int r, int count, const double *Q, double *drmm, double *rmm, int *rank_drm, int *rank_rme,
                   double *sv_drm, double *sv_rme, double *work, int *at);

/* drm_kernel_eval in two halves for loops (model.c): the checks that do not depend on the
 * inputs' values, once (a, r: out, the kernel's sz_arg and sz_res), then one evaluation per call,
 * which still checks its inputs and outputs (DRM_ERR_NONFINITE, DRM_ERR_KERNEL, DRM_ERR_OVERFLOW as
 * drm_kernel_eval). in and out: as for drm_kernel_eval, non-NULL. */
int drm__kernel_prepare(const drm_model *m, const drm_data *wk, int k, drm_int *a, drm_int *r);
int drm__kernel_run(const drm_model *m, drm_data *wk, int k, drm_int a, drm_int r, const double *const *in,
                    double *const *out);

#endif
