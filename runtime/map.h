/* map.h: the reconfiguration map (runtime/measures.c, with runtime/map_fixed.c's fixed-size loop
 * for the 4-link arm's x-y maps): the DRM and RME of one point under a hand task on another, at
 * many configurations of a generated model, in one loop over the model's kernels (the sweeps).
 * The spec (drm_map_spec) names the two points and their Jacobians' rows; gradient.h and climb.h
 * take the same spec. Layout, workspace, statuses, rtol and units: status.h; the model tables
 * and their workspace: drm_model.h. */
#ifndef DRM_MAP_H
#define DRM_MAP_H

#include <stddef.h>

#include "drm_model.h"
#include "status.h"

#ifdef __cplusplus
extern "C" {
#endif

/* cffi-begin */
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
/* cffi-end */

#ifdef __cplusplus
}
#endif
#endif
