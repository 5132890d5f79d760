/* The humanoid_r_froll walker table, written by codegen/emit.py: do not edit. */
#ifndef DRM_WALKER_MODEL_HUMANOID_R_FROLL_H
#define DRM_WALKER_MODEL_HUMANOID_R_FROLL_H
#include "walker.h"
#ifdef __cplusplus
extern "C" {
#endif
/* nv = 26; contacts: heel_in_s, heel_out_s, ball_in_s, ball_out_s, toe_s, heel_in_f, heel_out_f, ball_in_f, ball_out_f, toe_f */
extern const drm_walker_model drm_walker_model_humanoid_r_froll;
/* cffi-begin */
const drm_walker_model *drm_walker_model_humanoid_r_froll_get(void);
/* cffi-end */
#ifdef __cplusplus
}
#endif
#endif
