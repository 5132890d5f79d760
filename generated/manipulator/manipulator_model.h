/* The manipulator model table, written by codegen/emit.py: do not edit. */
#ifndef DRM_MODEL_MANIPULATOR_H
#define DRM_MODEL_MANIPULATOR_H
#include "drm_model.h"
#ifdef __cplusplus
extern "C" {
#endif
/* nv = 4; points: tip1, tip2, tip3, tip4 */
extern const drm_model drm_model_manipulator;
/* cffi-begin */
/* the same table through a function, for FFI layers that cannot take a const's address */
const drm_model *drm_model_manipulator_get(void);
/* cffi-end */
#ifdef __cplusplus
}
#endif
#endif
