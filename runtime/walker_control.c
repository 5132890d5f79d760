/* walker_control.c: the paper's controller (eqs. 25-27) as the walker samples it, with the added
 * swing-foot clearance torques, and the step target's base x_s (the head's x at a swap or a
 * reset). It reads the state and writes s.tau and s.x_s; it calls no other walker file
 * (walker_internal.h draws the files' calls). docs/walker.md, "Controller", says what each term is. */
#include <math.h>

#include "walker_internal.h"

#define PI_ 3.14159265358979323846

/* x_s: the head's x now (true world: the mirror keeps x), the step target's base */
int walker__mark_head(drm_walker *w) {
  int st = walker__eval1(w, w->k_P, w->s.q, w->P);
  if (st != DRM_OK) return st;
  w->s.x_s = w->P[0 + 3 * w->wm->head_point];
  return DRM_OK;
}

/* the controller, sampled at the current state: tau = J_h^T K_p dp (eq. 25) on the actuated
 * coordinates, + tau_f5 (eq. 26) + tau_w11 (eq. 27), + the swing knee's and ankle's clearance
 * torques (docs/walker.md, "Controller"), + the balance torque on the waist roll (k_roll, d_roll)
 * and the floating foot's levelling on its ankle roll (k_level, d_level) */
int walker__control(drm_walker *w) {
  const drm_walker_model *wm = w->wm;
  drm_walker_state *s = &w->s;
  double dp[3], ph;
  int i, st, hp = wm->head_point;
  if ((st = walker__eval1(w, w->k_P, s->q, w->P)) != DRM_OK) return st;
  if ((st = walker__eval1(w, w->k_Jhead, s->q, w->J6)) != DRM_OK) return st;
  if (w->p.target_mode == DRM_WALKER_TARGET_STEP)
    dp[0] = s->x_s + w->p.target_lead + w->p.v_d * (s->t - s->t1) - w->P[0 + 3 * hp];
  else
    dp[0] = w->p.head_x0 + w->p.v_d * s->t - w->P[0 + 3 * hp];
  dp[1] = (s->side ? -w->p.head_y : w->p.head_y) - w->P[1 + 3 * hp];
  dp[2] = w->p.head_z - w->P[2 + 3 * hp];
  for (i = 0; i < w->nv; ++i)
    s->tau[i] = wm->actuated[i] ? w->J6[0 + i * 6] * w->p.kp[0] * dp[0] + w->J6[1 + i * 6] * w->p.kp[1] * dp[1] +
                                      w->J6[2 + i * 6] * w->p.kp[2] * dp[2]
                                : 0.0;
  ph = 2.0 * PI_ * (s->t - s->t1) / w->p.period;
  for (i = 0; i < DRM_WALKER_NSRC; ++i) w->src_tau[i] = 0.0;
  w->src_joint[DRM_WALKER_SRC_HIP] = wm->hip_f;
  w->src_joint[DRM_WALKER_SRC_WAIST] = wm->waist_roll;
  w->src_joint[DRM_WALKER_SRC_SWING_KNEE] = wm->knee_f;
  w->src_joint[DRM_WALKER_SRC_SWING_ANKLE] = wm->ankle_f;
  w->src_joint[DRM_WALKER_SRC_BALANCE] = wm->waist_roll;
  w->src_tau[DRM_WALKER_SRC_HIP] = w->p.amp_f5 * cos(ph);
  /* +amp_w11 sin on right support; on left support -amp_w11 sin in left coordinates, which the
   * mirror (S = -1 on the roll joint) turns into +amp_w11 sin in the model world's right ones */
  w->src_tau[DRM_WALKER_SRC_WAIST] = w->p.amp_w11 * sin(ph);
  if (w->p.amp_f6 != 0.0)
    w->src_tau[DRM_WALKER_SRC_SWING_KNEE] =
        w->p.amp_f6 * cos(2.0 * PI_ * (s->t - s->t1) / w->p.period_f6 + w->p.phase_f6);
  if (w->p.amp_f7 != 0.0)
    w->src_tau[DRM_WALKER_SRC_SWING_ANKLE] =
        w->p.amp_f7 * cos(2.0 * PI_ * (s->t - s->t1) / w->p.period_f6 + w->p.phase_f7);
  /* the balance torque: the support root's roll fed back to the waist roll (a root with a roll
   * coordinate only; the mirror flips both, so the law is the same on either support) */
  if (wm->nroot == 6 && (w->p.k_roll != 0.0 || w->p.d_roll != 0.0)) {
    int rx = wm->root[5];
    w->src_tau[DRM_WALKER_SRC_BALANCE] = -(w->p.k_roll * s->q[rx] + w->p.d_roll * s->qd[rx]);
  }
  for (i = DRM_WALKER_SRC_HIP; i <= DRM_WALKER_SRC_BALANCE; ++i) s->tau[w->src_joint[i]] += w->src_tau[i];
  /* the landing foot levelled: the floating foot's sole tilt about its length fed back to its
   * ankle roll (the mirror flips both, so the law is the same on either support) */
  w->src_joint[DRM_WALKER_SRC_LEVEL_FOOT] = wm->has_ankle_roll ? wm->ankle_roll_f : 0;
  if (wm->has_ankle_roll && (w->p.k_level != 0.0 || w->p.d_level != 0.0)) {
    int j = wm->ankle_roll_f;
    const double *R;
    double yz;
    if ((st = walker__eval1(w, w->k_poses, s->q, w->poses)) != DRM_OK) return st;
    R = w->poses + 12 * j + 3; /* the foot's rotation, column-major: R[3..5] its y axis */
    yz = R[5] > 1.0 ? 1.0 : (R[5] < -1.0 ? -1.0 : R[5]);
    w->src_tau[DRM_WALKER_SRC_LEVEL_FOOT] = -(w->p.k_level * asin(yz) + w->p.d_level * s->qd[j]);
    s->tau[j] += w->src_tau[DRM_WALKER_SRC_LEVEL_FOOT];
  }
  return DRM_OK;
}
