/* drm.h: dense linear algebra and the manipulability measures of the paper (DME, RME, DRM).
 *
 * Conventions for every function here:
 * - matrices are dense and column-major: element (i, j) of an (r x c) matrix X is X[i + j r];
 * - the caller owns all memory: each function that needs scratch takes `work` with its length
 *   `nwork` in doubles, and a companion `*_work(...)` says how many it needs;
 * - the return value is a status: DRM_OK (0) or a negative enum drm_status; outputs are only
 *   written when the status is DRM_OK;
 * - inputs must be finite (DRM_ERR_NONFINITE otherwise); dimensions must lie in 1..DRM_MAX_DIM;
 * - `rtol` is the explicit rank tolerance: singular values sigma_i <= rtol * sigma_1 count as
 *   zero; it must lie in [0, 1).
 *
 * Symbols: n generalized coordinates; m rows of the measured link's task (J_j is m x n); k rows
 * of the hand task (J_n is k x n); M the (n x n) inertia matrix.
 */
#ifndef DRM_H
#define DRM_H

#include <stddef.h>

#include "drm_model.h"

#ifdef __cplusplus
extern "C" {
#endif

/* cffi-begin */
enum drm_status {
  DRM_OK = 0,
  DRM_ERR_NULL = -1,           /* a required pointer is NULL */
  DRM_ERR_DIM = -2,            /* a dimension is out of range or inconsistent */
  DRM_ERR_NONFINITE = -3,      /* an input holds NaN or Inf */
  DRM_ERR_NOT_SPD = -4,        /* a matrix that must be symmetric positive definite is not */
  DRM_ERR_WORKSPACE = -5,      /* the workspace is too short */
  DRM_ERR_KERNEL = -6,         /* a generated kernel returned nonzero */
  DRM_ERR_NO_CONVERGENCE = -7, /* the Jacobi SVD did not converge */
  DRM_ERR_DOMAIN = -8,         /* an argument is outside its domain (tolerance, direction) */
  DRM_ERR_NOT_FOUND = -9       /* no such kernel or point in the model */
};

#define DRM_MAX_DIM 1024

/* a static message for any int (unknown codes give "unknown status") */
const char *drm_status_message(int status);

/* ---- linear algebra ------------------------------------------------------------------------ */

/* A = L L^T. A: (n x n) symmetric, only its lower triangle is read; L: (n x n), lower
 * triangular on return (the upper triangle is zeroed). L may alias A. */
int drm_cholesky(int n, const double *A, double *L);

/* solve L L^T X = B in place. L: (n x n) from drm_cholesky; B: (n x nrhs), becomes X. */
int drm_cholesky_solve(int n, const double *L, int nrhs, double *B);

/* thin SVD A = U diag(s) V^T by one-sided Jacobi, p = min(m, n).
 * A: (m x n); U: (m x p); s: (p), descending, >= 0; V: (n x p). U and V have orthonormal columns,
 * also where s is zero. */
size_t drm_svd_work(int m, int n);
int drm_svd(int m, int n, const double *A, double *U, double *s, double *V, double *work, size_t nwork);

/* Moore-Penrose pseudo-inverse with an explicit rank tolerance.
 * A: (m x n); Aplus: (n x m); rank: out, may be NULL. */
size_t drm_pinv_work(int m, int n);
int drm_pinv(int m, int n, const double *A, double rtol, double *Aplus, int *rank, double *work, size_t nwork);

/* P = I_n - B^+ B, the projector onto the null space of B. B: (k x n); P: (n x n). */
size_t drm_nullspace_projector_work(int k, int n);
int drm_nullspace_projector(int k, int n, const double *B, double rtol, double *P, int *rank, double *work,
                            size_t nwork);

/* ---- the measures' matrices ---------------------------------------------------------------- */

/* DME, eq. (8): E = J_j M^-1. M: (n x n) SPD; Jj: (m x n); E: (m x n). */
size_t drm_dme_work(int n, int m);
int drm_dme_matrix(int n, int m, const double *M, const double *Jj, double *E, double *work, size_t nwork);

/* RME: R = J_j (I - J_n^+ J_n). Jj: (m x n); Jn: (k x n); R: (m x n); rank_n: rank of J_n, may be
 * NULL. */
size_t drm_rme_work(int n, int m, int k);
int drm_rme_matrix(int n, int m, int k, const double *Jj, const double *Jn, double rtol, double *R, int *rank_n,
                   double *work, size_t nwork);

/* DRM, eq. (15): A = J_j M^-1 (I - B^+ B) with B = J_n M^-1.
 * M: (n x n) SPD; Jj: (m x n); Jn: (k x n); A: (m x n); rank_b: rank of B, may be NULL.
 * The offset of eq. (13), o = J_j' q' + J_j M^-1 B^+ (r_nd'' - J_n' q'), so that link j's
 * acceleration is r_j'' = o + A l1, is written to `offset` (m) when offset is not NULL; it then
 * needs jdqd_j (m) = J_j' q', jdqd_n (k) = J_n' q' and rnd (k) = r_nd'', else they may be NULL.
 * Here tau~ = tau - h - g - D q' as in eq. (5). */
size_t drm_drm_work(int n, int m, int k);
int drm_drm_matrix(int n, int m, int k, const double *M, const double *Jj, const double *Jn, const double *jdqd_j,
                   const double *jdqd_n, const double *rnd, double rtol, double *A, double *offset, int *rank_b,
                   double *work, size_t nwork);

/* ---- an ellipsoid's measures, from its matrix ---------------------------------------------- */

typedef struct drm_ellipsoid {
  int rank;       /* r: singular values above rtol * sigma_1 */
  double measure; /* product of the r nonzero singular values (DRMM, RMM, DMM); 0 if r = 0 */
  double volume;  /* volume of the r-dimensional ellipsoid: 2 s1 (segment), pi s1 s2 (ellipse),
                     4/3 pi s1 s2 s3, ...; 0 if r = 0 */
} drm_ellipsoid;

/* A: (m x n) the measure's matrix (E, R or A_j); s: (p = min(m, n)) singular values, descending;
 * axes: (m x p) principal axes (U's columns; the ellipsoid's semi-axes are s_i axes_i); axes may
 * be NULL; out: may be NULL. */
size_t drm_ellipsoid_work(int m, int n);
int drm_ellipsoid_analyze(int m, int n, const double *A, double rtol, double *s, double *axes, drm_ellipsoid *out,
                          double *work, size_t nwork);

/* volume of an r-dimensional ellipsoid with semi-axes s[0..r) (r = 0 gives 0) */
int drm_ellipsoid_volume(int r, const double *s, double *volume);

/* reach along a unit direction: ||A^T d||. A: (m x n); d: (m), |d| = 1 within 1e-9. */
int drm_reach(int m, int n, const double *A, const double *d, double *reach);

/* DRMSI, eq. (24): W = sum_j a_j V_j over count links. */
int drm_drmsi(int count, const double *weights, const double *volumes, double *out);

/* ---- maps over many configurations (the sweeps) -------------------------------------------- */

typedef struct drm_map_spec {
  int point_j;     /* measured point (index into the model's points) */
  int point_n;     /* hand point */
  int m;           /* rows of point_j's 6-row Jacobian used, 1..6 */
  int k;           /* rows of point_n's 6-row Jacobian used, 1..6 */
  int rows_j[6];   /* which rows: 0..2 linear x y z, 3..5 angular */
  int rows_n[6];
  double rtol;
} drm_map_spec;

/* per configuration c (column c of Q: (nv x count)), writes
 *   drmm[c], rmm[c]: DRMM and RMM of point_j;   rank_drm[c], rank_rme[c] (may be NULL);
 *   sv_drm, sv_rme: (p x count), p = min(m, nv), singular values (may be NULL).
 * A failure at any configuration stops the map and returns its status, with *failed_at (may be
 * NULL) set to that configuration. */
size_t drm_map_work(const drm_model *model, const drm_map_spec *spec);
int drm_reconfiguration_map(const drm_model *model, drm_work *wk, const drm_map_spec *spec, int count,
                            const double *Q, double *drmm, double *rmm, int *rank_drm, int *rank_rme,
                            double *sv_drm, double *sv_rme, int *failed_at, double *work, size_t nwork);
/* cffi-end */

#ifdef __cplusplus
}
#endif
#endif
