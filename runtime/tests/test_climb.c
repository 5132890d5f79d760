/* test_climb.c: cmocka tests of runtime/climb.c: the null-space climb on the arm reaches the
 * map's peak with the held task still, and refuses bad arguments. */
#include "test_common.h"
#include "climb.h"
#include "manipulator_model.h"
#include "map.h"

/* from the RMM peak (90, 90) deg, holding link 2's and link 4's tips on y = 0 (the sweep's posture
 * family), the climb of link 2's DRMM ends within 1 deg of the 1-deg grid's peak, (144, 149) for the
 * rod arm (test_measures.c's test_map_finds_the_paper_peaks holds the grid to it) */
static void test_climb_reaches_the_grid_peak(void **state) {
  const drm_model *m = &drm_model_manipulator;
  drm_map_spec sp = arm_spec(m);
  drm_climb_params p;
  drm_data wk;
  enum { IT = 2000 };
  size_t nb = drm_data_work_size(m), nwork;
  double *buf = malloc(nb * sizeof(double));
  double q0[4] = {-PI / 4, PI / 2, -PI / 2, PI / 2}, *Q = malloc(4 * (IT + 1) * sizeof(double)), meas[IT + 1],
         drift[IT + 1], *work, *qe;
  int steps, i;
  (void)state;
  memset(&p, 0, sizeof p);
  p.kind = DRM_MEASURE_DRMM;
  p.nheld = 2;
  p.held_point[0] = sp.point_n;
  p.held_row[0] = 1;
  p.held_point[1] = sp.point_j;
  p.held_row[1] = 1;
  p.gain = 1.0;
  p.max_step = 0.05;
  p.min_step = 1e-7;
  p.limit_margin = 1e-3;
  p.iterations = IT;
  nwork = drm_climb_work_size(m, &sp, &p);
  work = malloc(nwork * sizeof(double));
  assert_non_null(buf);
  assert_non_null(work);
  assert_non_null(Q);
  assert_int_equal(drm_data_init(&wk, m, buf, nb), DRM_OK);
  assert_int_equal(drm_climb(m, &wk, &sp, &p, q0, Q, meas, drift, &steps, work, nwork), DRM_OK);
  assert_true(steps > 10 && steps < IT);
  for (i = 1; i <= steps; ++i) assert_true(meas[i] >= meas[i - 1] && drift[i] < 1e-12);
  qe = Q + 4 * (size_t)steps;
  assert_true(fabs(qe[1] * 180 / PI - 144.0) <= 1.0 && fabs(qe[3] * 180 / PI - 149.0) <= 1.0);
  assert_true(fabs(qe[0] + qe[1] / 2) < 1e-9);
  /* bad arguments */
  assert_int_equal(drm_climb(m, &wk, &sp, &p, q0, Q, meas, drift, NULL, work, nwork), DRM_ERR_NULL);
  assert_int_equal(drm_climb(m, &wk, &sp, &p, q0, Q, meas, drift, &steps, work, nwork - 1), DRM_ERR_WORKSPACE);
  assert_int_equal(steps, -1);
  p.gain = -1.0;
  assert_int_equal(drm_climb_work_size(m, &sp, &p), 0);
  assert_int_equal(drm_climb(m, &wk, &sp, &p, q0, Q, meas, drift, &steps, work, nwork), DRM_ERR_DOMAIN);
  p.gain = 1.0;
  p.held_row[1] = 6;
  assert_int_equal(drm_climb(m, &wk, &sp, &p, q0, Q, meas, drift, &steps, work, nwork), DRM_ERR_DOMAIN);
  p.held_row[1] = 1;
  q0[0] = NAN;
  assert_int_equal(drm_climb(m, &wk, &sp, &p, q0, Q, meas, drift, &steps, work, nwork), DRM_ERR_NONFINITE);
  free(work);
  free(Q);
  free(buf);
}

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_climb_reaches_the_grid_peak),
  };
  return cmocka_run_group_tests(tests, NULL, NULL);
}
