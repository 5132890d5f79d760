/* The manipulator tree table (runtime/tree.h), written by codegen/tree.py: do not edit. */
#include "manipulator_tree.h"

static const int manipulator_tree_parent[4] = {
  -1, /* q1 */
  0, /* q2 */
  1, /* q3 */
  2, /* q4 */
};

static const int manipulator_tree_kind[4] = {
  2,
  2,
  2,
  2,
};

static const int manipulator_tree_placed[4] = {
  0,
  0,
  0,
  0,
};

static const double manipulator_tree_axis[12] = {
  0.0, 0.0, 1.0,
  0.0, 0.0, 1.0,
  0.0, 0.0, 1.0,
  0.0, 0.0, 1.0,
};

static const double manipulator_tree_rot[36] = {
  1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0,
  1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0,
  1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0,
  1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0,
};

static const double manipulator_tree_xyz[12] = {
  0.0, 0.0, 0.0,
  0.3, 0.0, 0.0,
  0.3, 0.0, 0.0,
  0.3, 0.0, 0.0,
};

static const double manipulator_tree_mass[4] = {
  1.0, /* link1 */
  1.0, /* link2 */
  1.0, /* link3 */
  1.0, /* link4 */
};

static const double manipulator_tree_com[12] = {
  0.15, 0.0, 0.0,
  0.15, 0.0, 0.0,
  0.15, 0.0, 0.0,
  0.15, 0.0, 0.0,
};

static const double manipulator_tree_inertia[24] = {
  0.0, 0.0075, 0.0075, 0.0, 0.0, 0.0,
  0.0, 0.0075, 0.0075, 0.0, 0.0, 0.0,
  0.0, 0.0075, 0.0075, 0.0, 0.0, 0.0,
  0.0, 0.0075, 0.0075, 0.0, 0.0, 0.0,
};

static const int manipulator_tree_point_link[4] = {
  0, /* tip1 */
  1, /* tip2 */
  2, /* tip3 */
  3, /* tip4 */
};

static const double manipulator_tree_point_offset[12] = {
  0.3, 0.0, 0.0,
  0.3, 0.0, 0.0,
  0.3, 0.0, 0.0,
  0.3, 0.0, 0.0,
};

const drm_tree drm_tree_manipulator = {
  "manipulator",
  4,
  manipulator_tree_parent,
  manipulator_tree_kind,
  manipulator_tree_placed,
  manipulator_tree_axis,
  manipulator_tree_rot,
  manipulator_tree_xyz,
  manipulator_tree_mass,
  manipulator_tree_com,
  manipulator_tree_inertia,
  0.0,
  {0.0, -9.81, 0.0},
  NULL
};

const drm_tree *drm_tree_manipulator_get(void) { return &drm_tree_manipulator; }

const drm_tree_points drm_tree_points_manipulator = {4, manipulator_tree_point_link, manipulator_tree_point_offset};
