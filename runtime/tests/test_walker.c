/* test_walker.c: cmocka tests of runtime/walker.c, the walker's public API and its parameters:
 * bad arguments get statuses. */
#include "test_common.h"

#ifdef HAVE_WALKER
/* bad arguments: each a status, nothing written */
static void test_walker_refuses_bad_arguments(void **state) {
  const drm_walker_model *wm = &drm_walker_model_humanoid_r_ext;
  drm_walker_params p;
  drm_walker *w = NULL;
  size_t nb = drm_walker_work_size(wm);
  double *buf = malloc(nb * sizeof(double));
  double q[DRM_WALKER_MAX_NV] = {0}, qd[DRM_WALKER_MAX_NV] = {0};
  (void)state;
  assert_non_null(buf);
  assert_int_equal(drm_walker_work_size(NULL), 0);
  drm_walker_default_params(wm, &p);
  assert_int_equal(drm_walker_init(buf, nb - 1, wm, &p, &w), DRM_ERR_WORKSPACE);
  p.dt_control = 1e-300;
  assert_int_equal(drm_walker_init(buf, nb, wm, &p, &w), DRM_ERR_DOMAIN);
  drm_walker_default_params(wm, &p);
  p.lower[7] = p.upper[7];
  assert_int_equal(drm_walker_init(buf, nb, wm, &p, &w), DRM_ERR_DOMAIN);
  drm_walker_default_params(wm, &p);
  p.erp = 1.0;
  assert_int_equal(drm_walker_init(buf, nb, wm, &p, &w), DRM_ERR_DOMAIN);
  drm_walker_default_params(wm, &p);
  assert_int_equal(drm_walker_init(buf, nb, wm, &p, &w), DRM_OK);
  assert_int_equal(drm_walker_reset(w, q, qd, 2), DRM_ERR_DOMAIN);
  q[2] = -0.01; /* the supporting foot 1 cm under the floor */
  assert_int_equal(drm_walker_reset(w, q, qd, 0), DRM_ERR_DOMAIN);
  q[2] = 0.0;
  qd[3] = NAN;
  assert_int_equal(drm_walker_reset(w, q, qd, 0), DRM_ERR_NONFINITE);
  assert_int_equal(drm_walker_integrate(w, q, -1.0, 1), DRM_ERR_DOMAIN);
  free(buf);
}

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_walker_refuses_bad_arguments),
  };
  return cmocka_run_group_tests(tests, NULL, NULL);
}
#else
/* no walker table generated: nothing to test */
int main(void) { return 0; }
#endif
