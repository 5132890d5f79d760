/* climb.h: the null-space climb (runtime/climb.c): a kinematic controller that climbs the exact
 * gradient of a point's measure (gradient.h) while holding a task still, within the model's joint
 * limits. Workspace and statuses: status.h; the spec of the two points: map.h; the measure
 * kinds: gradient.h. */
#ifndef DRM_CLIMB_H
#define DRM_CLIMB_H

#include <stddef.h>

#include "drm_model.h"
#include "gradient.h"
#include "map.h"
#include "status.h"

#ifdef __cplusplus
extern "C" {
#endif

/* cffi-begin */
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
