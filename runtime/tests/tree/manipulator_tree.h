/* The manipulator tree table, written by codegen/tree.py: do not edit. */
#ifndef DRM_TREE_MANIPULATOR_H
#define DRM_TREE_MANIPULATOR_H
#include "tree.h"
#ifdef __cplusplus
extern "C" {
#endif
/* nv = 4 */
extern const drm_tree drm_tree_manipulator;
/* points: tip1, tip2, tip3, tip4 */
extern const drm_tree_points drm_tree_points_manipulator;
/* cffi-begin */
const drm_tree *drm_tree_manipulator_get(void);
/* cffi-end */
#ifdef __cplusplus
}
#endif
#endif
