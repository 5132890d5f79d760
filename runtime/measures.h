/* measures.h: the manipulability measures of the paper (runtime/measures.c): the matrices of
 * the DME (eq. 8), the RME and the DRM (eq. 15, with the offset of eq. 13), the ellipsoid of
 * such a matrix (its singular values, axes, measure and volume), the reach along a direction
 * and the DRMSI (eq. 24); and the matrices with their ellipsoids as row-major batches
 * (runtime/batch.c). Layout, workspace, statuses, rtol, units, the batches' conventions and the
 * symbols n, m, k, M: status.h. */
#ifndef DRM_MEASURES_H
#define DRM_MEASURES_H

#include <stddef.h>

#include "status.h"

#ifdef __cplusplus
extern "C" {
#endif

/* cffi-begin */
/* ---- the measures' matrices ---------------------------------------------------------------- */

/* DME, eq. (8): E = J_j M^-1; work: drm_dme_work_size(n, m).
 * M: (n x n) SPD [kg m^2] (lower triangle read); Jj: (m x n) [m/rad]; E: (m x n) out
 * [m/s^2 per N m]. Not SPD: DRM_ERR_NOT_SPD. */
size_t drm_dme_work_size(int n, int m);
int drm_dme_matrix(int n, int m, const double *M, const double *Jj, double *E, double *work, size_t nwork);

/* RME: R = J_j (I - J_n^+ J_n); work: drm_rme_work_size(n, m, k).
 * Jj: (m x n), Jn: (k x n) the measured and the hand task's Jacobians [m/rad], same frame;
 * R: (m x n) out [m/rad]; rank_n: out, rank of J_n (0..min(k, n)), may be NULL. */
size_t drm_rme_work_size(int n, int m, int k);
int drm_rme_matrix(int n, int m, int k, const double *Jj, const double *Jn, double rtol, double *R, int *rank_n,
                   double *work, size_t nwork);

/* DRM, eq. (15): A = J_j M^-1 (I - B^+ B) with B = J_n M^-1; work: drm_drme_work_size(n, m, k).
 * M: (n x n) SPD [kg m^2] (lower triangle read); Jj: (m x n), Jn: (k x n) the measured and the
 * hand task's Jacobians [m/rad], same frame; A: (m x n) out [m/s^2 per N m]: link j's
 * acceleration per unit of the null-space torque l1 [N m]; rank_b: out, rank of B, may be NULL.
 * The offset of eq. (13), o = J_j' q' + J_j M^-1 B^+ (r_nd'' - J_n' q'), so that link j's
 * acceleration is r_j'' = o + A l1 [m/s^2], is written to `offset` (m) when offset is not NULL;
 * it then needs jdqd_j (m) = J_j' q' [m/s^2], jdqd_n (k) = J_n' q' [m/s^2] and rnd (k) = r_nd''
 * (the hand's desired acceleration) [m/s^2], else they may be NULL (DRM_ERR_NULL if offset is
 * given without all three). Here tau~ = tau - h - g - D q' as in eq. (5).
 * A's singular directions at the projection's rounding level, (n + m) eps ||J_j M^-1||_F, are
 * removed: at a posture where link j cannot move without moving the hand, A is exactly zero
 * (rank 0) rather than rounding noise. drm_rme_matrix does the same with ||J_j||_F. */
size_t drm_drme_work_size(int n, int m, int k);
int drm_drme_matrix(int n, int m, int k, const double *M, const double *Jj, const double *Jn, const double *jdqd_j,
                   const double *jdqd_n, const double *rnd, double rtol, double *A, double *offset, int *rank_b,
                   double *work, size_t nwork);

/* ---- an ellipsoid's measures, from its matrix ---------------------------------------------- */

typedef struct drm_ellipsoid {
  int rank;       /* r: singular values above rtol * sigma_1 */
  double measure; /* product of the r nonzero singular values (DRMM, RMM, DMM); 0 if r = 0 */
  double volume;  /* volume of the r-dimensional ellipsoid: 2 s1 (segment), pi s1 s2 (ellipse),
                     4/3 pi s1 s2 s3, ...; 0 if r = 0 */
} drm_ellipsoid;

/* the ellipsoid of a measure's matrix; work: drm_ellipsoid_work_size(m, n).
 * A: (m x n) in, the measure's matrix (E, R or A_j); s: (p = min(m, n)) out, singular values,
 * descending, in A's units; axes: (m x p) out, unit principal axes in the frame of A's rows (U's
 * columns; the semi-axes are s_i axes_i), may be NULL; out: rank, measure, volume, may be NULL.
 * A measure or volume too large for a double gives DRM_ERR_OVERFLOW. */
size_t drm_ellipsoid_work_size(int m, int n);
int drm_ellipsoid_analyze(int m, int n, const double *A, double rtol, double *s, double *axes, drm_ellipsoid *out,
                          double *work, size_t nwork);

/* volume of an r-dimensional ellipsoid with semi-axes s (r) >= 0 (a negative one gives
 * DRM_ERR_DOMAIN); r in 0..DRM_MAX_DIM, r = 0 gives 0 and s may then be NULL; no workspace.
 * volume: out, in s's units to the power r. */
int drm_ellipsoid_volume(int r, const double *s, double *volume);

/* reach along a unit direction: ||A^T d||, no workspace. A: (m x n); d: (m), a direction in
 * the frame of A's rows, |d| = 1 within 1e-9 (DRM_ERR_DOMAIN otherwise); reach: out, A's units. */
int drm_reach(int m, int n, const double *A, const double *d, double *reach);

/* DRMSI, eq. (24): W = sum_j a_j V_j over count links (1..DRM_MAX_DIM), no workspace.
 * weights: (count) a_j; volumes: (count) V_j; out: W. */
int drm_drmsi(int count, const double *weights, const double *volumes, double *out);

/* ---- the batches (row-major, status.h) ----------------------------------------------------- */

/* drm_ellipsoid_analyze: A (m x n) in; s (p) out; axes (m x p) out, may be NULL; out (count
 * structs), may be NULL */
size_t drm_ellipsoid_batch_work_size(int m, int n);
int drm_ellipsoid_batch(int m, int n, int count, const double *A, double rtol, double *s, double *axes,
                        drm_ellipsoid *out, int *failed_at, double *work, size_t nwork);
/* drm_dme_matrix, then drm_ellipsoid_analyze of its E: M (n x n) SPD, in, which must also be
 * symmetric to 1e-12 of its largest entry (DRM_ERR_DOMAIN otherwise: drm_dme_matrix reads one
 * triangle, a batch refuses an M that is another matrix); Jj (m x n) in; E (m x n) out; s (p),
 * axes (m x p, may be NULL), out (may be NULL): E's ellipsoid, p = min(m, n) */
size_t drm_dme_batch_work_size(int n, int m);
int drm_dme_batch(int n, int m, int count, const double *M, const double *Jj, double rtol, double *E, double *s,
                  double *axes, drm_ellipsoid *out, int *failed_at, double *work, size_t nwork);
/* drm_rme_matrix, then the ellipsoid of its R: Jj (m x n), Jn (k x n) in; R (m x n) out;
 * rank_n (count ints, may be NULL); s, axes, out as drm_dme_batch */
size_t drm_rme_batch_work_size(int n, int m, int k);
int drm_rme_batch(int n, int m, int k, int count, const double *Jj, const double *Jn, double rtol, double *R,
                  int *rank_n, double *s, double *axes, drm_ellipsoid *out, int *failed_at, double *work,
                  size_t nwork);
/* drm_drme_matrix, then the ellipsoid of its A: M (n x n) as drm_dme_batch, Jj (m x n), Jn (k x n)
 * in; jdqd_j (m), jdqd_n (k), rnd (k) in, read only when offset (m, out) is not NULL; A (m x n)
 * out; rank_b (count ints, may be NULL); s, axes, out as drm_dme_batch */
size_t drm_drme_batch_work_size(int n, int m, int k);
int drm_drme_batch(int n, int m, int k, int count, const double *M, const double *Jj, const double *Jn,
                  const double *jdqd_j, const double *jdqd_n, const double *rnd, double rtol, double *A,
                  double *offset, int *rank_b, double *s, double *axes, drm_ellipsoid *out, int *failed_at,
                  double *work, size_t nwork);
/* cffi-end */

#ifdef __cplusplus
}
#endif
#endif
