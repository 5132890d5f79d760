/* The humanoid_r_ext model table, written by codegen/emit.py: do not edit. */
#ifndef DRM_MODEL_HUMANOID_R_EXT_H
#define DRM_MODEL_HUMANOID_R_EXT_H
#include "drm_model.h"
#ifdef __cplusplus
extern "C" {
#endif
/* nv = 22; points: head, neck, ankle_s, knee_s, hip_s, pelvis, lumbar, thorax, hip_f, knee_f, ankle_f, ball_f, heel_f, toe_f, shoulder_s, elbow_s, wrist_s, shoulder_f, elbow_f, wrist_f, heel_s, ball_s, toe_s */
extern const drm_model drm_model_humanoid_r_ext;
/* cffi-begin */
/* the same table through a function, for FFI layers that cannot take a const's address */
const drm_model *drm_model_humanoid_r_ext_get(void);
/* cffi-end */
#ifdef __cplusplus
}
#endif
#endif
