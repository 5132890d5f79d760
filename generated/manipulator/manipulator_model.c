/* The manipulator model table, written by codegen/emit.py: do not edit. */
#include <math.h>
#include "manipulator_model.h"
#include "manipulator.h"

static const char *const manipulator_point_names[] = {
  "tip1",
  "tip2",
  "tip3",
  "tip4",
};

static const char *const manipulator_joint_names[] = {
  "q1",
  "q2",
  "q3",
  "q4",
};

static const double manipulator_damping[4] = {
  2.0,
  2.0,
  2.0,
  2.0,
};

static const double manipulator_lower[4] = {
  -HUGE_VAL,
  -HUGE_VAL,
  -HUGE_VAL,
  -HUGE_VAL,
};

static const double manipulator_upper[4] = {
  HUGE_VAL,
  HUGE_VAL,
  HUGE_VAL,
  HUGE_VAL,
};

static const drm_kernel manipulator_kernels[] = {
  {"manipulator_mass_matrix", DRM_KERNEL_MASS_MATRIX, -1, 1, 1, manipulator_mass_matrix, manipulator_mass_matrix_work},
  {"manipulator_bias", DRM_KERNEL_BIAS, -1, 2, 1, manipulator_bias, manipulator_bias_work},
  {"manipulator_gravity", DRM_KERNEL_GRAVITY, -1, 1, 1, manipulator_gravity, manipulator_gravity_work},
  {"manipulator_point_positions", DRM_KERNEL_POINT_POSITIONS, -1, 1, 1, manipulator_point_positions, manipulator_point_positions_work},
  {"manipulator_link_poses", DRM_KERNEL_LINK_POSES, -1, 1, 1, manipulator_link_poses, manipulator_link_poses_work},
  {"manipulator_com", DRM_KERNEL_COM, -1, 1, 1, manipulator_com, manipulator_com_work},
  {"manipulator_com_jacobian", DRM_KERNEL_COM_JACOBIAN, -1, 1, 1, manipulator_com_jacobian, manipulator_com_jacobian_work},
  {"manipulator_com_jacobian_dot_qdot", DRM_KERNEL_COM_JACOBIAN_DOT_QDOT, -1, 2, 1, manipulator_com_jacobian_dot_qdot, manipulator_com_jacobian_dot_qdot_work},
  {"manipulator_jac_tip1", DRM_KERNEL_JACOBIAN, 0, 1, 1, manipulator_jac_tip1, manipulator_jac_tip1_work},
  {"manipulator_jac_tip2", DRM_KERNEL_JACOBIAN, 1, 1, 1, manipulator_jac_tip2, manipulator_jac_tip2_work},
  {"manipulator_jac_tip3", DRM_KERNEL_JACOBIAN, 2, 1, 1, manipulator_jac_tip3, manipulator_jac_tip3_work},
  {"manipulator_jac_tip4", DRM_KERNEL_JACOBIAN, 3, 1, 1, manipulator_jac_tip4, manipulator_jac_tip4_work},
  {"manipulator_jdqd_tip1", DRM_KERNEL_JACOBIAN_DOT_QDOT, 0, 2, 1, manipulator_jdqd_tip1, manipulator_jdqd_tip1_work},
  {"manipulator_jdqd_tip2", DRM_KERNEL_JACOBIAN_DOT_QDOT, 1, 2, 1, manipulator_jdqd_tip2, manipulator_jdqd_tip2_work},
  {"manipulator_jdqd_tip3", DRM_KERNEL_JACOBIAN_DOT_QDOT, 2, 2, 1, manipulator_jdqd_tip3, manipulator_jdqd_tip3_work},
  {"manipulator_jdqd_tip4", DRM_KERNEL_JACOBIAN_DOT_QDOT, 3, 2, 1, manipulator_jdqd_tip4, manipulator_jdqd_tip4_work},
  {"manipulator_dynamics", DRM_KERNEL_DYNAMICS, -1, 2, 4, manipulator_dynamics, manipulator_dynamics_work},
  {"manipulator_jacobians", DRM_KERNEL_JACOBIANS, -1, 1, 1, manipulator_jacobians, manipulator_jacobians_work},
  {"manipulator_mass_bias_gravity", DRM_KERNEL_MASS_BIAS_GRAVITY, -1, 2, 3, manipulator_mass_bias_gravity, manipulator_mass_bias_gravity_work},
  {"manipulator_mass_jacobians", DRM_KERNEL_MASS_JACOBIANS, -1, 1, 2, manipulator_mass_jacobians, manipulator_mass_jacobians_work},
  {"manipulator_mass_jacobians_dir", DRM_KERNEL_MASS_JACOBIANS_DIR, -1, 2, 2, manipulator_mass_jacobians_dir, manipulator_mass_jacobians_dir_work},
  {"manipulator_mass_jacobians_adj", DRM_KERNEL_MASS_JACOBIANS_ADJ, -1, 3, 1, manipulator_mass_jacobians_adj, manipulator_mass_jacobians_adj_work},
};

const drm_model drm_model_manipulator = {
  "manipulator",
  4,
  4,
  22,
  4.0,
  {0.0, -9.81, 0.0},
  manipulator_joint_names,
  manipulator_point_names,
  manipulator_damping,
  manipulator_kernels,
  "2fa60d5a80a5b628d7b43dd5b2773be67de2b71106e3d3b9b34bba514b166927",
  manipulator_lower,
  manipulator_upper,
  NULL
};

const drm_model *drm_model_manipulator_get(void) { return &drm_model_manipulator; }
