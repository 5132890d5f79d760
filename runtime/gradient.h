/* gradient.h: the exact gradients of the measures (runtime/gradient.c): drm_measure_adjoint, the
 * partial derivatives of a DMM, RMM or DRMM with respect to M, J_j and J_n, and
 * drm_measure_gradient, its derivative with respect to a generated model's configuration q
 * through the model's derivative kernels (docs/gradient.md). Layout, workspace, statuses, rtol,
 * units and the symbols n, m, k, M: status.h; the measures' matrices and drm_ellipsoid:
 * measures.h; the spec of the two points: map.h. */
#ifndef DRM_GRADIENT_H
#define DRM_GRADIENT_H

#include <stddef.h>

#include "drm_model.h"
#include "map.h"
#include "measures.h"
#include "status.h"

#ifdef __cplusplus
extern "C" {
#endif

/* cffi-begin */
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
/* cffi-end */

#ifdef __cplusplus
}
#endif
#endif
