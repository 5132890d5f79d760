/* test_walker_step.c: cmocka tests of runtime/walker_step.c: the support swap's relabelling
 * moves no point and refuses non-finite rates; a drop onto the floor keeps the contact invariants
 * and reruns bit for bit. */
#include "test_common.h"

#ifdef HAVE_WALKER
/* the swap map reads qd only to copy it: an Inf rate came back in qdn with DRM_OK once */
static void test_walker_swap_map_refuses_nonfinite_rates(void **state) {
  double *buf;
  drm_walker *w = walker_at_start(&buf, NULL);
  double q[DRM_WALKER_MAX_NV] = {0}, qd[DRM_WALKER_MAX_NV] = {0}, qn[DRM_WALKER_MAX_NV], qdn[DRM_WALKER_MAX_NV];
  (void)state;
  assert_int_equal(drm_walker_swap_map(w, q, qd, qn, qdn), DRM_OK);
  qd[10] = -INFINITY;
  assert_int_equal(drm_walker_swap_map(w, q, qd, qn, qdn), DRM_ERR_NONFINITE);
  qd[10] = 0.0;
  q[4] = NAN;
  assert_int_equal(drm_walker_swap_map(w, q, qd, qn, qdn), DRM_ERR_NONFINITE);
  free(buf);
}

/* the swap is a relabelling: at random postures every named point is where it was (names
 * trading roles, the world mirrored), and swapping twice is the identity; on table wm */
static void swap_map_moves_nothing(const drm_walker_model *wm) {
  const drm_model *m = wm->model;
  double *buf, *wbuf;
  drm_walker *w = walker_at_start_on(wm, &buf, NULL);
  drm_data wk;
  size_t nw = drm_data_work_size(m);
  int kP = drm_find_kernel(m, DRM_KERNEL_POINT_POSITIONS, -1), trial, i, k, nv = m->nv;
  uint64_t seed = 11;
  assert_true(m->npoints <= 64);
  wbuf = malloc(nw * sizeof(double));
  assert_non_null(wbuf);
  assert_int_equal(drm_data_init(&wk, m, wbuf, nw), DRM_OK);
  for (trial = 0; trial < 20; ++trial) {
    double q[DRM_WALKER_MAX_NV], qd[DRM_WALKER_MAX_NV], qn[DRM_WALKER_MAX_NV], qdn[DRM_WALKER_MAX_NV];
    double q2[DRM_WALKER_MAX_NV], qd2[DRM_WALKER_MAX_NV], Pa[3 * 64], Pb[3 * 64];
    const double *in[1];
    double *out[1];
    fill_random(&seed, (size_t)nv, q);
    fill_random(&seed, (size_t)nv, qd);
    assert_int_equal(drm_walker_swap_map(w, q, qd, qn, qdn), DRM_OK);
    in[0] = q, out[0] = Pa;
    assert_int_equal(drm_kernel_eval(m, &wk, kP, in, out), DRM_OK);
    in[0] = qn, out[0] = Pb;
    assert_int_equal(drm_kernel_eval(m, &wk, kP, in, out), DRM_OK);
    for (k = 0; k < m->npoints; ++k) {
      /* the same physical point under its other role's name */
      char name[64];
      const char *n = m->point_names[k];
      size_t len = strlen(n);
      int j;
      assert_true(len < sizeof name);
      memcpy(name, n, len + 1);
      if (len > 2 && name[len - 2] == '_' && (name[len - 1] == 's' || name[len - 1] == 'f'))
        name[len - 1] = name[len - 1] == 's' ? 'f' : 's';
      j = drm_find_point(m, name);
      assert_true(j >= 0);
      assert_true(fabs(Pa[3 * k] - Pb[3 * j]) < 1e-12);
      assert_true(fabs(Pa[3 * k + 1] + Pb[3 * j + 1]) < 1e-12); /* mirrored */
      assert_true(fabs(Pa[3 * k + 2] - Pb[3 * j + 2]) < 1e-12);
    }
    assert_int_equal(drm_walker_swap_map(w, qn, qdn, q2, qd2), DRM_OK);
    for (i = 0; i < nv; ++i) {
      assert_true(fabs(q2[i] - q[i]) < 1e-12);
      assert_true(fabs(qd2[i] - qd[i]) < 1e-12);
    }
  }
  free(wbuf);
  free(buf);
}

static void test_walker_swap_map_moves_nothing(void **state) {
  (void)state;
  swap_map_moves_nothing(&drm_walker_model_humanoid_r_ext);
}

#ifdef HAVE_WALKER_FREE
/* the root free in all six coordinates: its yaw, pitch and roll are read back from the floating
 * toe link's rotation */
static void test_walker_swap_map_moves_nothing_free(void **state) {
  (void)state;
  swap_map_moves_nothing(&drm_walker_model_humanoid_r_free);
}
#endif

#ifdef HAVE_WALKER_FROLL
/* the same root with an ankle roll joint on each leg: the swap relabels the two rolls */
static void test_walker_swap_map_moves_nothing_froll(void **state) {
  (void)state;
  swap_map_moves_nothing(&drm_walker_model_humanoid_r_froll);
}
#endif

/* dropped 2 cm onto the floor under gravity alone: no foot point below 1 mm, no pulling impulse,
 * no step whose impulses add energy; and a second walker doing the same is bit for bit the same */
static void test_walker_drop_and_rerun(void **state) {
  const drm_walker_model *wm = &drm_walker_model_humanoid_r_ext;
  drm_walker_params p;
  double *b1, *b2;
  drm_walker *w1, *w2;
  drm_walker_state s1, s2;
  double q[DRM_WALKER_MAX_NV] = {0}, qd[DRM_WALKER_MAX_NV] = {0}, tau[DRM_WALKER_MAX_NV] = {0};
  int k;
  (void)state;
  drm_walker_default_params(wm, &p);
  w1 = walker_at_start(&b1, &p);
  w2 = walker_at_start(&b2, &p);
  q[2] = 0.02, q[5] = -0.15, q[6] = 0.3, q[7] = 0.15, q[8] = -0.3, q[9] = 0.5;
  qd[0] = 0.3;
  assert_int_equal(drm_walker_reset(w1, q, qd, 0), DRM_OK);
  assert_int_equal(drm_walker_reset(w2, q, qd, 0), DRM_OK);
  for (k = 0; k < 300; ++k) {
    assert_int_equal(drm_walker_integrate(w1, tau, 1e-3, 1), DRM_OK);
    assert_int_equal(drm_walker_integrate(w2, tau, 1e-3, 1), DRM_OK);
  }
  assert_int_equal(drm_walker_get_state(w1, &s1), DRM_OK);
  assert_int_equal(drm_walker_get_state(w2, &s2), DRM_OK);
  assert_true(s1.load_mask != 0u);
  assert_true(s1.min_foot_z > -1e-3);
  assert_true(s1.min_normal_impulse >= 0.0);
  assert_true(s1.max_step_contact_work <= 1e-9);
  assert_true(s1.max_friction_ratio <= 1.0 + 1e-9);
  assert_true(s1.work_contact < 0.0); /* the landing took energy out */
  assert_memory_equal(s1.q, s2.q, sizeof s1.q);
  assert_memory_equal(s1.qd, s2.qd, sizeof s1.qd);
  assert_memory_equal(&s1.energy, &s2.energy, sizeof s1.energy);
  free(b1);
  free(b2);
}

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_walker_swap_map_refuses_nonfinite_rates),
      cmocka_unit_test(test_walker_swap_map_moves_nothing),
#ifdef HAVE_WALKER_FREE
      cmocka_unit_test(test_walker_swap_map_moves_nothing_free),
#endif
#ifdef HAVE_WALKER_FROLL
      cmocka_unit_test(test_walker_swap_map_moves_nothing_froll),
#endif
      cmocka_unit_test(test_walker_drop_and_rerun),
  };
  return cmocka_run_group_tests(tests, NULL, NULL);
}
#else
/* no walker table generated: nothing to test */
int main(void) { return 0; }
#endif
