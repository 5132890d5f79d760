/* The manipulator_paper model table, written by codegen/emit.py: do not edit. */
#include <math.h>
#include "manipulator_paper_model.h"
#include "manipulator_paper.h"

static const char *const manipulator_paper_point_names[] = {
  "tip1",
  "tip2",
  "tip3",
  "tip4",
};

static const char *const manipulator_paper_joint_names[] = {
  "q1",
  "q2",
  "q3",
  "q4",
};

static const double manipulator_paper_damping[4] = {
  2.0,
  2.0,
  2.0,
  2.0,
};

static const double manipulator_paper_lower[4] = {
  -HUGE_VAL,
  -HUGE_VAL,
  -HUGE_VAL,
  -HUGE_VAL,
};

static const double manipulator_paper_upper[4] = {
  HUGE_VAL,
  HUGE_VAL,
  HUGE_VAL,
  HUGE_VAL,
};

static const drm_kernel manipulator_paper_kernels[] = {
  {"manipulator_paper_mass_matrix", DRM_KERNEL_MASS_MATRIX, -1, 1, 1, manipulator_paper_mass_matrix, manipulator_paper_mass_matrix_work},
  {"manipulator_paper_bias", DRM_KERNEL_BIAS, -1, 2, 1, manipulator_paper_bias, manipulator_paper_bias_work},
  {"manipulator_paper_gravity", DRM_KERNEL_GRAVITY, -1, 1, 1, manipulator_paper_gravity, manipulator_paper_gravity_work},
  {"manipulator_paper_point_positions", DRM_KERNEL_POINT_POSITIONS, -1, 1, 1, manipulator_paper_point_positions, manipulator_paper_point_positions_work},
  {"manipulator_paper_link_poses", DRM_KERNEL_LINK_POSES, -1, 1, 1, manipulator_paper_link_poses, manipulator_paper_link_poses_work},
  {"manipulator_paper_com", DRM_KERNEL_COM, -1, 1, 1, manipulator_paper_com, manipulator_paper_com_work},
  {"manipulator_paper_com_jacobian", DRM_KERNEL_COM_JACOBIAN, -1, 1, 1, manipulator_paper_com_jacobian, manipulator_paper_com_jacobian_work},
  {"manipulator_paper_com_jacobian_dot_qdot", DRM_KERNEL_COM_JACOBIAN_DOT_QDOT, -1, 2, 1, manipulator_paper_com_jacobian_dot_qdot, manipulator_paper_com_jacobian_dot_qdot_work},
  {"manipulator_paper_jac_tip1", DRM_KERNEL_JACOBIAN, 0, 1, 1, manipulator_paper_jac_tip1, manipulator_paper_jac_tip1_work},
  {"manipulator_paper_jac_tip2", DRM_KERNEL_JACOBIAN, 1, 1, 1, manipulator_paper_jac_tip2, manipulator_paper_jac_tip2_work},
  {"manipulator_paper_jac_tip3", DRM_KERNEL_JACOBIAN, 2, 1, 1, manipulator_paper_jac_tip3, manipulator_paper_jac_tip3_work},
  {"manipulator_paper_jac_tip4", DRM_KERNEL_JACOBIAN, 3, 1, 1, manipulator_paper_jac_tip4, manipulator_paper_jac_tip4_work},
  {"manipulator_paper_jdqd_tip1", DRM_KERNEL_JACOBIAN_DOT_QDOT, 0, 2, 1, manipulator_paper_jdqd_tip1, manipulator_paper_jdqd_tip1_work},
  {"manipulator_paper_jdqd_tip2", DRM_KERNEL_JACOBIAN_DOT_QDOT, 1, 2, 1, manipulator_paper_jdqd_tip2, manipulator_paper_jdqd_tip2_work},
  {"manipulator_paper_jdqd_tip3", DRM_KERNEL_JACOBIAN_DOT_QDOT, 2, 2, 1, manipulator_paper_jdqd_tip3, manipulator_paper_jdqd_tip3_work},
  {"manipulator_paper_jdqd_tip4", DRM_KERNEL_JACOBIAN_DOT_QDOT, 3, 2, 1, manipulator_paper_jdqd_tip4, manipulator_paper_jdqd_tip4_work},
  {"manipulator_paper_dynamics", DRM_KERNEL_DYNAMICS, -1, 2, 4, manipulator_paper_dynamics, manipulator_paper_dynamics_work},
  {"manipulator_paper_jacobians", DRM_KERNEL_JACOBIANS, -1, 1, 1, manipulator_paper_jacobians, manipulator_paper_jacobians_work},
  {"manipulator_paper_mass_bias_gravity", DRM_KERNEL_MASS_BIAS_GRAVITY, -1, 2, 3, manipulator_paper_mass_bias_gravity, manipulator_paper_mass_bias_gravity_work},
  {"manipulator_paper_mass_jacobians", DRM_KERNEL_MASS_JACOBIANS, -1, 1, 2, manipulator_paper_mass_jacobians, manipulator_paper_mass_jacobians_work},
  {"manipulator_paper_mass_jacobians_dir", DRM_KERNEL_MASS_JACOBIANS_DIR, -1, 2, 2, manipulator_paper_mass_jacobians_dir, manipulator_paper_mass_jacobians_dir_work},
  {"manipulator_paper_mass_jacobians_adj", DRM_KERNEL_MASS_JACOBIANS_ADJ, -1, 3, 1, manipulator_paper_mass_jacobians_adj, manipulator_paper_mass_jacobians_adj_work},
};

const drm_model drm_model_manipulator_paper = {
  "manipulator_paper",
  4,
  4,
  22,
  4.0,
  {0.0, -9.81, 0.0},
  manipulator_paper_joint_names,
  manipulator_paper_point_names,
  manipulator_paper_damping,
  manipulator_paper_kernels,
  "37e5e0f7f9b797c5c59bc267bc721c0d8b7fdf919901c9b39837c1ade5903720",
  manipulator_paper_lower,
  manipulator_paper_upper,
  NULL
};

const drm_model *drm_model_manipulator_paper_get(void) { return &drm_model_manipulator_paper; }
