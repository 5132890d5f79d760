/* linalg.h: the dense linear algebra the measures are built from (runtime/linalg.c): the
 * Cholesky factorisation and its solve, the thin SVD by one-sided Jacobi, the Moore-Penrose
 * pseudo-inverse with an explicit rank tolerance and the null-space projector, each also as a
 * row-major batch (runtime/batch.c). Layout, workspace, statuses, rtol and the batches'
 * conventions: status.h. */
#ifndef DRM_LINALG_H
#define DRM_LINALG_H

#include <stddef.h>

#include "status.h"

#ifdef __cplusplus
extern "C" {
#endif

/* cffi-begin */
/* A = L L^T, no workspace. A: (n x n) symmetric positive definite, only its lower triangle is
 * read (NaN or Inf there: DRM_ERR_NONFINITE); L: (n x n) out, lower triangular with a positive
 * diagonal (its upper triangle is zeroed). L may alias A. A pivot at or below 64 eps times its
 * diagonal entry gives DRM_ERR_NOT_SPD. */
int drm_cholesky(int n, const double *A, double *L);

/* solve L L^T X = B in place, no workspace. L: (n x n) from drm_cholesky (only its lower
 * triangle is read; a diagonal entry <= 0 gives DRM_ERR_NOT_SPD); B: (n x nrhs) in, X out;
 * nrhs in 1..DRM_MAX_DIM. */
int drm_cholesky_solve(int n, const double *L, int nrhs, double *B);

/* thin SVD A = U diag(s) V^T by one-sided Jacobi, p = min(m, n); work: drm_svd_work_size(m, n).
 * A: (m x n) in; U: (m x p) out; s: (p) out, descending, >= 0; V: (n x p) out. U and V have
 * orthonormal columns, also where s is zero. A is scaled by a power of two first, so any finite A
 * works; DRM_ERR_NO_CONVERGENCE if the sweeps do not settle (not seen in practice). */
size_t drm_svd_work_size(int m, int n);
int drm_svd(int m, int n, const double *A, double *U, double *s, double *V, double *work, size_t nwork);

/* Moore-Penrose pseudo-inverse with an explicit rank tolerance; work: drm_pinv_work_size(m, n).
 * A: (m x n) in; Aplus: (n x m) out, in the reciprocal units of A; rank: out (0..min(m, n)), may
 * be NULL. */
size_t drm_pinv_work_size(int m, int n);
int drm_pinv(int m, int n, const double *A, double rtol, double *Aplus, int *rank, double *work, size_t nwork);

/* P = I_n - B^+ B, the orthogonal projector onto the null space of B (dimensionless,
 * symmetric); work: drm_nullspace_projector_work_size(k, n).
 * B: (k x n) in; P: (n x n) out; rank: out, rank of B (0..min(k, n)), may be NULL. */
size_t drm_nullspace_projector_work_size(int k, int n);
int drm_nullspace_projector(int k, int n, const double *B, double rtol, double *P, int *rank, double *work,
                            size_t nwork);

/* the batches (row-major, status.h): */
/* drm_svd: A (m x n) in; U (m x p), s (p), V (n x p) out, p = min(m, n) */
size_t drm_svd_batch_work_size(int m, int n);
int drm_svd_batch(int m, int n, int count, const double *A, double *U, double *s, double *V, int *failed_at,
                  double *work, size_t nwork);
/* drm_pinv: A (m x n) in; Aplus (n x m) out; rank (count ints) out, may be NULL */
size_t drm_pinv_batch_work_size(int m, int n);
int drm_pinv_batch(int m, int n, int count, const double *A, double rtol, double *Aplus, int *rank, int *failed_at,
                   double *work, size_t nwork);
/* drm_nullspace_projector: B (k x n) in; P (n x n) out; rank (count ints) out, may be NULL */
size_t drm_nullspace_projector_batch_work_size(int k, int n);
int drm_nullspace_projector_batch(int k, int n, int count, const double *B, double rtol, double *P, int *rank,
                                  int *failed_at, double *work, size_t nwork);
/* cffi-end */

#ifdef __cplusplus
}
#endif
#endif
