/* The humanoid_r_froll model table, written by codegen/emit.py: do not edit. */
#ifndef DRM_MODEL_HUMANOID_R_FROLL_H
#define DRM_MODEL_HUMANOID_R_FROLL_H
#include "drm_model.h"
#ifdef __cplusplus
extern "C" {
#endif
/* nv = 26; points: head, neck, ankle_s, knee_s, hip_s, pelvis, lumbar, thorax, hip_f, knee_f, ankle_f, ball_f, heel_f, toe_f, shoulder_s, elbow_s, wrist_s, shoulder_f, elbow_f, wrist_f, heel_s, ball_s, toe_s, heel_in_s, ball_in_s, heel_out_s, ball_out_s, heel_in_f, ball_in_f, heel_out_f, ball_out_f */
extern const drm_model drm_model_humanoid_r_froll;
/* cffi-begin */
/* the same table through a function, for FFI layers that cannot take a const's address */
const drm_model *drm_model_humanoid_r_froll_get(void);
/* cffi-end */
#ifdef __cplusplus
}
#endif
#endif
