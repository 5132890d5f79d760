/* status.h: what every drmkernels header shares: the status codes every call returns (enum
 * drm_status) and their messages, the largest dimension any call takes (DRM_MAX_DIM), and the
 * conventions below. Every other header includes it; the conventions hold for every function of
 * linalg.h, measures.h, map.h, gradient.h and climb.h, and a header says so where one of its
 * functions departs from them (drm_model.h, tree.h and walker.h state their own).
 *
 * - layout: matrices are dense and column-major, without padding: element (i, j) of an (r x c)
 *   matrix X is X[i + j r]; a vector (r) is r consecutive doubles. Shapes are written next to
 *   each argument as (rows x columns). Inputs are const and only read; outputs must not overlap
 *   inputs or each other unless a function says so (only drm_cholesky's L may alias A).
 * - workspace: the caller owns all memory. A function that needs scratch takes `work`, `nwork`
 *   (a length in doubles, any alignment of double), and has a companion `*_work_size(dims)` that
 *   returns how many doubles it needs (0 for dimensions out of range). The sizes depend only on
 *   the dimensions: query them once at set-up and size static buffers from them; none of the
 *   queries taking dimensions exceeds 4 (n + m + k)^2 doubles (a test holds them to it). A
 *   shorter `nwork` gives DRM_ERR_WORKSPACE; work's contents on entry do not matter and are
 *   garbage on return.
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
 * - batches (the *_batch functions of linalg.h and measures.h): each solves count (>= 0)
 *   problems of the same dimensions, problem c's arrays following problem c-1's without gaps,
 *   and is the function it names applied to each problem in turn (the same arithmetic: the same
 *   bits). Unlike everything else here, every matrix of a batch is dense and ROW-major (C order,
 *   as numpy holds it): element (i, j) of problem t's (r x c) matrix X is X[t r c + i c + j];
 *   the shapes written next to a batch's arguments are one problem's. work:
 *   *_batch_work_size(dims) doubles, shared by all the problems. Every required pointer must be
 *   non-NULL, also for count = 0. No output may overlap an input or another output over its
 *   whole batch: DRM_ERR_OVERLAP. A failure at problem c stops the loop and returns its status
 *   with *failed_at (may be NULL) = c (-1 on success or an error before the first problem); the
 *   problems before it are written.
 *
 * Symbols: n generalized coordinates; m rows of the measured link's task (J_j is m x n); k rows
 * of the hand task (J_n is k x n); M the (n x n) inertia matrix, symmetric positive definite.
 */
#ifndef DRM_STATUS_H
#define DRM_STATUS_H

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
/* cffi-end */

#ifdef __cplusplus
}
#endif
#endif
