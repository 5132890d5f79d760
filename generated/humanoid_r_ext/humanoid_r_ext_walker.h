/* The humanoid_r_ext walker table, written by codegen/emit.py: do not edit. */
#ifndef DRM_WALKER_MODEL_HUMANOID_R_EXT_H
#define DRM_WALKER_MODEL_HUMANOID_R_EXT_H
#include "walker.h"
#ifdef __cplusplus
extern "C" {
#endif
/* nv = 22; contacts: heel_s, ball_s, toe_s, heel_f, ball_f, toe_f */
extern const drm_walker_model drm_walker_model_humanoid_r_ext;
/* cffi-begin */
const drm_walker_model *drm_walker_model_humanoid_r_ext_get(void);
/* cffi-end */
#ifdef __cplusplus
}
#endif
#endif
