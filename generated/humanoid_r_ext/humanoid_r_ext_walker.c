/* The humanoid_r_ext walker table, written by codegen/emit.py from codegen/humanoid_model.py's
 * walker_table(): do not edit. */
#include "humanoid_r_ext_walker.h"
#include "humanoid_r_ext_model.h"

static const int humanoid_r_ext_swap_source[22] = {-1, -1, -1, -1, 11, 10, 9, 8, 7, 6, 5, 4, 12, 13, 14, 18, 19, 20, 15, 16, 17, 21};
static const double humanoid_r_ext_swap_sign[22] = {1.0, -1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, -1.0, -1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0};
static const int humanoid_r_ext_contact_point[6] = {20, 21, 22, 12, 11, 13};
static const int humanoid_r_ext_contact_foot[6] = {0, 0, 0, 1, 1, 1};
static const int humanoid_r_ext_contact_part[6] = {0, 1, 2, 0, 1, 2};
static const int humanoid_r_ext_actuated[22] = {0, 0, 0, 0, 0, 1, 1, 1, 1, 1, 1, 0, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1};

const drm_walker_model drm_walker_model_humanoid_r_ext = {
  &drm_model_humanoid_r_ext,
  {0, 1, 2, 3},
  {0.13, -0.135, 0.0},
  humanoid_r_ext_swap_source,
  humanoid_r_ext_swap_sign,
  11,
  11,
  6,
  humanoid_r_ext_contact_point,
  humanoid_r_ext_contact_foot,
  humanoid_r_ext_contact_part,
  humanoid_r_ext_actuated,
  0,
  1,
  8,
  9,
  10,
  14,
  12
};

const drm_walker_model *drm_walker_model_humanoid_r_ext_get(void) { return &drm_walker_model_humanoid_r_ext; }
