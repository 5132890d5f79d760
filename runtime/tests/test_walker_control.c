/* test_walker_control.c: cmocka tests of runtime/walker_control.c: the torque the walker holds
 * over a control period is the paper's controller (eqs. 25-27, with the swing-foot clearance
 * torques) at the state where the period began, recomputed here from the model's kernels and
 * walker.h's formulas: at a reset (t = t1 = 0) with the step target, with the clock target on left
 * support, and one period later. */
#include "test_common.h"
#include "walker.h"

#ifdef HAVE_WALKER
/* walker.h's controller at state s with parameters p, from the kernels of wm's model */
static void controller_tau(const drm_walker_model *wm, const drm_walker_params *p, const drm_walker_state *s,
                           double *tau) {
  const drm_model *m = wm->model;
  drm_data wk;
  double *buf = work_for(m, &wk), P[3 * 64], J[6 * DRM_WALKER_MAX_NV], dp[3], head[3], ts = s->t - s->t1;
  const double *in[1];
  double *out[1];
  int i, r, hp = wm->head_point;
  assert_true(m->npoints <= 64);
  in[0] = s->q;
  out[0] = P;
  assert_int_equal(drm_kernel_eval(m, &wk, drm_find_kernel(m, DRM_KERNEL_POINT_POSITIONS, -1), in, out), DRM_OK);
  out[0] = J;
  assert_int_equal(drm_kernel_eval(m, &wk, drm_find_kernel(m, DRM_KERNEL_JACOBIAN, hp), in, out), DRM_OK);
  for (r = 0; r < 3; ++r) head[r] = P[r + 3 * hp];
  /* p_d - p_h: the target's x on the step's or the clock's law, y mirrored on left support */
  dp[0] = (p->target_mode == DRM_WALKER_TARGET_STEP ? s->x_s + p->target_lead + p->v_d * ts
                                                    : p->head_x0 + p->v_d * s->t) - head[0];
  dp[1] = (s->side ? -p->head_y : p->head_y) - head[1];
  dp[2] = p->head_z - head[2];
  for (i = 0; i < m->nv; ++i) {
    tau[i] = 0.0;
    if (wm->actuated[i])
      for (r = 0; r < 3; ++r) tau[i] += J[r + 6 * i] * p->kp[r] * dp[r];
  }
  tau[wm->hip_f] += p->amp_f5 * cos(2.0 * PI * ts / p->period);
  tau[wm->waist_roll] += p->amp_w11 * sin(2.0 * PI * ts / p->period);
  tau[wm->knee_f] += p->amp_f6 * cos(2.0 * PI * ts / p->period_f6 + p->phase_f6);
  tau[wm->ankle_f] += p->amp_f7 * cos(2.0 * PI * ts / p->period_f6 + p->phase_f7);
  free(buf);
}

/* the walker's held torque against controller_tau at the state `at`, within rounding */
static void assert_controller(const drm_walker_params *p, const drm_walker_state *at, const drm_walker_state *now) {
  const drm_walker_model *wm = &drm_walker_model_humanoid_r_ext;
  double want[DRM_WALKER_MAX_NV], scale = 0.0;
  int i;
  controller_tau(wm, p, at, want);
  for (i = 0; i < wm->model->nv; ++i) scale = fmax(scale, fabs(want[i]));
  assert_true(scale > 0.0);
  for (i = 0; i < wm->model->nv; ++i) assert_true(fabs(now->tau[i] - want[i]) <= 1e-12 * scale);
}

/* at a reset: the step target's base x_s is the head's x, so the target leads it by target_lead */
static void test_walker_control_at_reset(void **state) {
  const drm_walker_model *wm = &drm_walker_model_humanoid_r_ext;
  drm_walker_params p;
  drm_walker_state s;
  double *buf, P[3 * 64];
  drm_walker *w;
  (void)state;
  drm_walker_default_params(wm, &p);
  assert_int_equal(p.target_mode, DRM_WALKER_TARGET_STEP);
  w = walker_at_start(&buf, &p);
  assert_int_equal(drm_walker_get_state(w, &s), DRM_OK);
  assert_true(s.t == 0.0 && s.t1 == 0.0 && s.side == 0);
  assert_true(wm->model->npoints <= 64);
  assert_int_equal(drm_walker_points(w, P), DRM_OK);
  assert_true(s.x_s == P[3 * wm->head_point]);
  assert_controller(&p, &s, &s);
  free(buf);
}

/* the clock target on left support: x_d = head_x0 + v_d t, y_d mirrored into the model world */
static void test_walker_control_clock_target_left_support(void **state) {
  const drm_walker_model *wm = &drm_walker_model_humanoid_r_ext;
  drm_walker_params p;
  drm_walker_state s;
  double *buf;
  drm_walker *w;
  (void)state;
  drm_walker_default_params(wm, &p);
  p.target_mode = DRM_WALKER_TARGET_CLOCK;
  p.head_x0 = 0.3;
  p.head_y = 0.05;
  w = walker_at_start(&buf, &p);
  assert_int_equal(drm_walker_get_state(w, &s), DRM_OK);
  assert_int_equal(drm_walker_reset(w, s.q, s.qd, 1), DRM_OK);
  assert_int_equal(drm_walker_get_state(w, &s), DRM_OK);
  assert_int_equal(s.side, 1);
  assert_controller(&p, &s, &s);
  free(buf);
}

/* one period on: the torque of the second period is the controller at the state the first left,
 * with t - t1 > 0 in the feed-forward terms */
static void test_walker_control_one_period_on(void **state) {
  const drm_walker_model *wm = &drm_walker_model_humanoid_r_ext;
  drm_walker_params p;
  drm_walker_state s1, s2;
  double *buf;
  drm_walker *w;
  (void)state;
  drm_walker_default_params(wm, &p);
  w = walker_at_start(&buf, &p);
  assert_int_equal(drm_walker_step(w), DRM_OK);
  assert_int_equal(drm_walker_get_state(w, &s1), DRM_OK);
  assert_true(s1.t > 0.0 && s1.steps == 0 && !s1.fell);
  assert_int_equal(drm_walker_step(w), DRM_OK);
  assert_int_equal(drm_walker_get_state(w, &s2), DRM_OK);
  assert_controller(&p, &s1, &s2);
  free(buf);
}

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_walker_control_at_reset),
      cmocka_unit_test(test_walker_control_clock_target_left_support),
      cmocka_unit_test(test_walker_control_one_period_on),
  };
  return cmocka_run_group_tests(tests, NULL, NULL);
}
#else
/* no walker table generated: nothing to test */
int main(void) { return 0; }
#endif
