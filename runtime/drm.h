/* drm.h: dense linear algebra and the manipulability measures of the paper (DME, RME, DRM).
 *
 * Conventions for every function here:
 * - layout: matrices are dense and column-major, without padding: element (i, j) of an (r x c)
 *   matrix X is X[i + j r]; a vector (r) is r consecutive doubles. Shapes are written next to
 *   each argument as (rows x columns). Inputs are const and only read; outputs must not overlap
 *   inputs or each other unless a function says so (only drm_cholesky's L may alias A).
 * - workspace: the caller owns all memory. A function that needs scratch takes `work`, `nwork`
 *   (a length in doubles, any alignment of double), and has a companion `*_work_size(dims)` that
 *   returns how many doubles it needs (0 for dimensions out of range). The sizes depend only on
 *   the dimensions: query them once at set-up and size static buffers from them; none of the
 *   queries taking dimensions exceeds 4 (n + m + k)^2 doubles (a test holds them to it). A shorter `nwork` gives DRM_ERR_WORKSPACE; work's contents on entry
 *   do not matter and are garbage on return.
 * - status: every function returns DRM_OK (0) or a negative enum drm_status, and checks its
 *   arguments before computing anything: a NULL required pointer gives DRM_ERR_NULL, a dimension
 *   outside 1..DRM_MAX_DIM DRM_ERR_DIM, an input holding NaN or Inf DRM_ERR_NONFINITE. On DRM_OK
 *   every output is finite: a result too large for a double gives DRM_ERR_OVERFLOW instead. On
 *   any error the outputs' contents are unspecified (they may be partly written).
 * - `rtol` is the explicit rank tolerance: singular values sigma_i <= rtol * sigma_1 count as
 *   zero; it must lie in [0, 1) (DRM_ERR_DOMAIN otherwise). 0 counts every nonzero value.
 * - units and frames: the functions are plain linear algebra and keep whatever units and frame
 *   their inputs have. With the model kernels' outputs (drm_model.h: SI units, Jacobian rows in
 *   world-aligned axes at the point) E and A_j map a torque [N m] to a task acceleration
 *   [m/s^2] (their entries in m/s^2 per N m = 1/(kg m)), R maps joint rates [rad/s] to task
 *   velocity [m/s] (entries in m/rad), in the frame of the Jacobian rows given; a measure (DMM,
 *   RMM, DRMM) is a product of r singular values, in those units to the power r.
 * - threads: no globals and no hidden state; calls with distinct outputs and workspaces may run
 *   concurrently (the model tables are read-only). No function allocates, prints or exits.
 *
 * Symbols: n generalized coordinates; m rows of the measured link's task (J_j is m x n); k rows
 * of the hand task (J_n is k x n); M the (n x n) inertia matrix, symmetric positive definite.
 */
/* Names beside libdrm (the graphics stack's Direct Rendering Manager library) and Linux's DRM
 * UAPI headers. The installed library is libdrmkernels (libdrmkernels.so.0, pkg-config module
 * drmkernels, CMake package DrmKernels, headers in include/drmkernels/, used as
 * <drmkernels/drm.h>): libdrm owns libdrm.so, -ldrm, libdrm.pc and include/libdrm/drm.h, Linux
 * include/drm/drm.h. The C names keep the drm_ / DRM_ prefix; checked against Debian bookworm's
 * libdrm-dev 2.4.114 (include/libdrm/, which carries the kernel's drm.h, drm_mode.h,
 * drm_fourcc.h and the driver headers, and xf86drm.h, xf86drmMode.h; Debian's linux-libc-dev
 * ships no include/drm/) and the exported symbols of libdrm.so.2 and libdrm_{amdgpu,intel,
 * nouveau,radeon}: no identifier in them is a macro, include guard, tag, typedef, enumerator or
 * function defined by our public headers or exported by libdrmkernels.so. Their API is drmXxx /
 * drmModeXxx, drm_intel_*, struct drm_<ioctl> (drm_version, drm_map, drm_mode_*, ...), DRM_IOCTL_*,
 * DRM_MODE_*, DRM_FORMAT_*, guards _DRM_H_, _XF86DRM_H_; ours drm_<measure or model>,
 * DRM_OK, DRM_ERR_*, DRM_KERNEL_*, DRM_WALKER_*, DRM_MAX_DIM, guards DRM_H, DRM_MODEL_H, ...
 * Both sets of headers compile in one translation unit and both libraries link into one program
 * (tests/test_examples.py, where libdrm-dev is installed). A future kernel header could still add
 * a drm_ name: the two share the prefix, not the names. */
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
  DRM_ERR_NO_CONVERGENCE = -7, /* an iteration did not converge (the Jacobi SVD; a contact law with no solution) */
  DRM_ERR_DOMAIN = -8,         /* an argument is outside its domain (tolerance, direction) */
  DRM_ERR_NOT_FOUND = -9,      /* no such kernel or point in the model */
  DRM_ERR_OVERFLOW = -10,      /* a result is too large for a double (finite inputs, infinite output) */
  DRM_ERR_SINGULAR = -11,      /* a square matrix that must be invertible is singular */
  DRM_ERR_OVERLAP = -12,      /* an output overlaps an input or another output (the batch calls) */
  DRM_ERR_RANK_CHANGE = -13    /* a rank changes within rounding here: the gradient does not exist */
};

#define DRM_MAX_DIM 1024

/* a static, NUL-terminated message for any int (unknown codes give "unknown status"); never NULL */
const char *drm_status_message(int status);

/* ---- linear algebra ------------------------------------------------------------------------ */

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

/* ---- maps over many configurations (the sweeps) -------------------------------------------- */

typedef struct drm_map_spec {
  int point_j;     /* measured point (index into the model's points, drm_find_point) */
  int point_n;     /* hand point */
  int m;           /* rows of point_j's 6-row Jacobian used, 1..6 */
  int k;           /* rows of point_n's 6-row Jacobian used, 1..6 */
  int rows_j[6];   /* which rows (first m read): 0..2 linear x y z [m/rad], 3..5 angular [rad/rad],
                      world-aligned axes at the point */
  int rows_n[6];   /* the same for the hand (first k read) */
  double rtol;     /* rank tolerance, [0, 1) */
} drm_map_spec;

/* the DRM and RME of point_j under the hand task on point_n at count configurations, in one
 * loop over the model's kernels. model: a generated table; wk: from drm_data_init for that model
 * (one per thread); spec: as above (a point, row count or row out of range: DRM_ERR_DIM; a bad
 * rtol: DRM_ERR_DOMAIN); work: drm_map_work_size(model, spec) doubles (0 for a bad spec).
 * Q: (nv x count) in, column c = configuration c [rad]; count >= 0. Per configuration c, writes
 *   drmm[c], rmm[c] (count): DRMM [(m/s^2 per N m)^r] and RMM [(m/rad)^r] of point_j;
 *   rank_drm[c], rank_rme[c] (count, may be NULL): their ranks r;
 *   sv_drm, sv_rme: (p x count), p = min(m, nv), singular values (may be NULL).
 * A failure at any configuration stops the map and returns its status, with *failed_at (may be
 * NULL) set to that configuration (-1 on success or an error before the first one); the
 * configurations before it are written. */
size_t drm_map_work_size(const drm_model *model, const drm_map_spec *spec);
int drm_reconfiguration_map(const drm_model *model, drm_data *wk, const drm_map_spec *spec, int count,
                            const double *Q, double *drmm, double *rmm, int *rank_drm, int *rank_rme,
                            double *sv_drm, double *sv_rme, int *failed_at, double *work, size_t nwork);
/* ---- batches: count problems of one size in one loop, row-major ---------------------------- */

/* Each function below solves count (>= 0) problems of the same dimensions, problem c's arrays
 * following problem c-1's without gaps, and is the function it names applied to each problem in
 * turn (the same arithmetic: the same bits). Unlike the rest of this header, every matrix here is
 * dense and ROW-major (C order, as numpy holds it): element (i, j) of problem t's (r x c)
 * matrix X is X[t r c + i c + j]; shapes below are one problem's. work: *_batch_work_size(dims) doubles,
 * shared by all the problems. Every required pointer must be non-NULL, also for count = 0. No
 * output may overlap an input or another output over its whole batch: DRM_ERR_OVERLAP. A failure
 * at problem c stops the loop and returns its status with *failed_at (may be NULL) = c (-1 on
 * success or an error before the first problem); the problems before it are written. */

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
/* ---- gradients of the measures (runtime/gradient.c) --------------------------------------- */

/* which measure: the product w of the nonzero singular values of E = J_j M^-1 (DMM), of
 * R = J_j (I - J_n^+ J_n) (RMM) or of A_j = J_j M^-1 (I - B^+ B), B = J_n M^-1 (DRMM) */
enum drm_measure_kind { DRM_MEASURE_DMM = 0, DRM_MEASURE_RMM = 1, DRM_MEASURE_DRMM = 2 };

/* The partial derivatives of a measure with respect to its inputs: with X the measure's matrix
 * (rank r, singular values s_1..s_r above the tolerance), dw = w tr(X_r^+ dX) = w sum_i u_i^T dX v_i
 * / s_i, taken through M^-1, the pseudo-inverse and the null-space projector (dP = -(B^+ dB P +
 * (B^+ dB P)^T), valid where B's rank is constant), so that for any perturbation
 *   dw = <Mbar, dM> + <Jjbar, dJj> + <Jnbar, dJn>,     <X, Y> = sum_ab X_ab Y_ab.
 * kind: enum drm_measure_kind (DRM_ERR_DOMAIN otherwise); M: (n x n) SPD (lower triangle read;
 * unused by the RMM, may be NULL there); Jj: (m x n); Jn: (k x n) (unused by the DMM, may be NULL
 * there, k then ignored); rtol as everywhere. Mbar: (n x n) out, symmetric [per kg m^2]; Jjbar:
 * (m x n) out; Jnbar: (k x n) out (unused by the DMM); each may be NULL (not computed). out: rank,
 * measure and volume (as drm_ellipsoid_analyze of the measure's matrix gives them), may be NULL;
 * the volume's partials are volume / measure times these (0 at rank 0). Rank 0: w = 0 and every
 * partial is 0. The gradient exists where the ranks are locally constant: a singular value of the
 * measure's matrix, or of the hand task's B (J_n for the RMM), within a factor 4 of its rank
 * threshold max(rtol s_1, the projection's rounding level) gives DRM_ERR_RANK_CHANGE.
 * work: drm_measure_adjoint_work_size(n, m, k) doubles. */
size_t drm_measure_adjoint_work_size(int n, int m, int k);
int drm_measure_adjoint(int kind, int n, int m, int k, const double *M, const double *Jj, const double *Jn,
                        double rtol, double *Mbar, double *Jjbar, double *Jnbar, drm_ellipsoid *out, double *work,
                        size_t nwork);

/* how drm_measure_gradient takes the derivatives of M(q) and J(q) */
enum drm_gradient_method {
  DRM_GRADIENT_AUTO = 0,    /* REVERSE where the model has the adjoint kernel, else FORWARD */
  DRM_GRADIENT_REVERSE = 1, /* the MASS_JACOBIANS_ADJ kernel: one call */
  DRM_GRADIENT_FORWARD = 2, /* the MASS_JACOBIANS_DIR kernel at v = e_1..e_nv: nv calls */
  DRM_GRADIENT_CENTRAL = 3  /* the oracle: central differences of the measure, step 1e-6 [rad], 2 nv
                               measures (kernels, drm_*_matrix, drm_ellipsoid_analyze) */
};

/* the gradient of point_j's measure under the hand task on point_n (spec as for the maps; the
 * DMM ignores point_n) at q (nv) [rad]: grad (nv) out, dw/dq [w's units per rad];
 * grad_volume (nv) out, may be NULL: the ellipsoid volume's gradient; out: the measure at q, may
 * be NULL. kind: enum drm_measure_kind, method: enum drm_gradient_method (DRM_ERR_DOMAIN
 * otherwise; DRM_ERR_NOT_FOUND if the model lacks the kernel it needs). Status as
 * drm_measure_adjoint (DRM_ERR_RANK_CHANGE where the gradient does not exist; the CENTRAL method
 * does not check this). work: drm_gradient_work_size(model, spec) doubles (0 for a bad spec). */
size_t drm_gradient_work_size(const drm_model *model, const drm_map_spec *spec);
int drm_measure_gradient(const drm_model *model, drm_data *wk, const drm_map_spec *spec, int kind, int method,
                         const double *q, double *grad, double *grad_volume, drm_ellipsoid *out, double *work,
                         size_t nwork);
/* ---- the null-space climb (runtime/climb.c) -------------------------------------------------- */

#define DRM_CLIMB_MAX_HELD 12

typedef struct drm_climb_params {
  int kind;              /* the measure climbed: enum drm_measure_kind, of spec's point_j and point_n */
  int nheld;             /* rows of the held task, 1..DRM_CLIMB_MAX_HELD */
  int held_point[DRM_CLIMB_MAX_HELD]; /* row i of the held task: point held_point[i] (model's index), */
  int held_row[DRM_CLIMB_MAX_HELD];   /* row held_row[i] of its Jacobian (0..2 position, 3..5 angular) */
  double gain;           /* k in dq = k N grad [rad per unit of the measure per rad], > 0 */
  double max_step;       /* the longest step |dq| [rad], > 0; halved whenever a step lowers the measure */
  double min_step;       /* stop once the cap falls below this [rad], >= 0 */
  double limit_margin;   /* a joint within this of a limit [rad] is held there if the step pushes out, >= 0 */
  int iterations;        /* at most this many steps, 0..10^7 */
} drm_climb_params;

/* A kinematic null-space controller that climbs the gradient of point_j's measure while holding
 * the held task (typically the hand's position) still:
 *   g = grad_q w(q) (drm_measure_gradient, AUTO);  dq = k (I - J_h+ J_h) g  with J_h the held rows'
 *   Jacobian, its columns of the joints held at a limit removed (those joints do not move); |dq|
 *   capped at the current cap and shortened so that no joint passes a limit (model->lower, upper);
 *   q' = q + dq, then up to 3 Gauss-Newton corrections q' += (J_p)+ (x0 - x_p(q')) of the held
 *   position rows' drift (angular rows are held to first order only); the step is kept if w(q') >=
 *   w(q), else undone and the cap halved.
 * It stops after `iterations` steps, when the cap falls below min_step, or when |dq| / k < 1e-12 (a
 * stationary point on the held task's self-motion manifold). q0 (nv) in, within the limits;
 * Q (nv x (iterations + 1)) out: column i the posture after step i (column 0 = q0); measure and
 * drift (iterations + 1) out: w there and the largest |x0 - x_p| of the held position rows [m]
 * (drift may be NULL); steps: out, the steps done (columns 0..steps are written). A status from
 * the gradient (DRM_ERR_RANK_CHANGE, ...) stops the climb and is returned, with steps and the
 * columns before it written. work: drm_climb_work_size(model, spec, params) doubles. */
size_t drm_climb_work_size(const drm_model *model, const drm_map_spec *spec, const drm_climb_params *params);
int drm_climb(const drm_model *model, drm_data *wk, const drm_map_spec *spec, const drm_climb_params *params,
              const double *q0, double *Q, double *measure, double *drift, int *steps, double *work, size_t nwork);
/* cffi-end */

#ifdef __cplusplus
}
#endif
#endif
