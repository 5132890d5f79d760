/* The humanoid_r_froll walker table, written by codegen/emit.py from codegen/humanoid_model.py's
 * walker_table(): do not edit. */
#include "humanoid_r_froll_walker.h"
#include "humanoid_r_froll_model.h"

static const int humanoid_r_froll_swap_source[26] = {-1, -1, -1, -1, -1, -1, 15, 14, 13, 12, 11, 10, 9, 8, 7, 6, 16, 17, 18, 22, 23, 24, 19, 20, 21, 25};
static const double humanoid_r_froll_swap_sign[26] = {1.0, -1.0, 1.0, -1.0, 1.0, -1.0, 1.0, -1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, -1.0, 1.0, 1.0, -1.0, -1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0};
static const int humanoid_r_froll_contact_point[10] = {23, 25, 24, 26, 22, 27, 29, 28, 30, 13};
static const int humanoid_r_froll_contact_foot[10] = {0, 0, 0, 0, 0, 1, 1, 1, 1, 1};
static const int humanoid_r_froll_contact_part[10] = {0, 0, 1, 1, 2, 0, 0, 1, 1, 2};
static const int humanoid_r_froll_contact_edge[10] = {1, 2, 1, 2, 0, 1, 2, 1, 2, 0};
static const int humanoid_r_froll_actuated[26] = {0, 0, 0, 0, 0, 0, 0, 1, 1, 1, 1, 1, 1, 1, 1, 0, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1};
static const char *const humanoid_r_froll_start_name[3] = {"crouch", "hip_f", "knee_f"};
static const double humanoid_r_froll_start_value[3] = {0.21, -0.2, 0.72};
/* (26 x 3), column-major: column j = the factors of start value j */
static const double humanoid_r_froll_start_factor[78] = {0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, -1.0, 2.0, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0};
static const double humanoid_r_froll_q0[26] = {0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, -0.21, 0.42, 0.21, -0.2, 0.72, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0};

const drm_walker_model drm_walker_model_humanoid_r_froll = {
  .model = &drm_model_humanoid_r_froll,
  .nroot = 6,
  .root = {0, 1, 2, 3, 4, 5},
  .root_origin = {0.13, -0.135, 0.0},
  .swap_source = humanoid_r_froll_swap_source,
  .swap_sign = humanoid_r_froll_swap_sign,
  .swap_point = 11,
  .swap_link = 15,
  .ncontacts = 10,
  .contact_point = humanoid_r_froll_contact_point,
  .contact_foot = humanoid_r_froll_contact_foot,
  .contact_part = humanoid_r_froll_contact_part,
  .contact_edge = humanoid_r_froll_contact_edge,
  .actuated = humanoid_r_froll_actuated,
  .head_point = 0,
  .neck_point = 1,
  .hip_f = 11,
  .knee_f = 12,
  .ankle_f = 13,
  .waist_roll = 18,
  .trunk_pitch = 16,
  .has_ankle_roll = 1,
  .ankle_roll_f = 14,
  .defaults = {
    .kp = {20.0, 290.0, 1100.0},
    .amp_f5 = 20.0,
    .amp_w11 = 50.0,
    .period = 1.85,
    .mu = 0.7,
    .dt_control = 0.003,
    .v_d = 0.62,
    .head_x0 = 0.0,
    .head_z = 2.16,
    .head_y = 0.0,
    .head_min_z = 1.0,
    .target_mode = DRM_WALKER_TARGET_STEP,
    .target_lead = 0.7,
    .resync_at_swap = 1,
    .swap_rule = DRM_WALKER_SWAP_FLAT,
    .amp_f6 = 25.2,
    .period_f6 = 1.85,
    .phase_f6 = 0.48,
    .amp_f7 = 23.5,
    .phase_f7 = 3.141592653589793,
    .k_ankle = 44.0,
    .ankle_rest = -0.07,
    .k_trunk = 117.0,
  },
  .nstart = 3,
  .start_name = humanoid_r_froll_start_name,
  .start_value = humanoid_r_froll_start_value,
  .start_factor = humanoid_r_froll_start_factor,
  .q0 = humanoid_r_froll_q0,
};

const drm_walker_model *drm_walker_model_humanoid_r_froll_get(void) { return &drm_walker_model_humanoid_r_froll; }
