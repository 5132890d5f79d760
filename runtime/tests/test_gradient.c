/* test_gradient.c: cmocka tests of runtime/gradient.c: the adjoint against differences of the
 * measures, the gradient's methods against each other on the arm, and bad arguments. */
#include "test_common.h"
#include "gradient.h"
#include "manipulator_model.h"
#include "map.h"
#include "measures.h"

/* the measure the public calls give, for the differences below */
static double measure_of_matrices(int kind, int n, int m, int k, const double *M, const double *Jj, const double *Jn,
                                  double *work, size_t nwork) {
  double A[6 * 8], s[6];
  drm_ellipsoid e;
  if (kind == DRM_MEASURE_DMM) assert_int_equal(drm_dme_matrix(n, m, M, Jj, A, work, nwork), DRM_OK);
  if (kind == DRM_MEASURE_RMM) assert_int_equal(drm_rme_matrix(n, m, k, Jj, Jn, 1e-9, A, NULL, work, nwork), DRM_OK);
  if (kind == DRM_MEASURE_DRMM)
    assert_int_equal(drm_drme_matrix(n, m, k, M, Jj, Jn, NULL, NULL, NULL, 1e-9, A, NULL, NULL, work, nwork), DRM_OK);
  assert_int_equal(drm_ellipsoid_analyze(m, n, A, 1e-9, s, NULL, &e, work, nwork), DRM_OK);
  return e.measure;
}

static void test_adjoint_is_the_derivative(void **state) {
  enum { N = 6, MM = 3, K = 2 };
  double R[N * N], M[N * N], Jj[MM * N], Jn[K * N], dM[N * N], dJj[MM * N], dJn[K * N], Mb[N * N], Jjb[MM * N],
      Jnb[K * N], Mp[N * N], Jjp[MM * N], Jnp[K * N], *work;
  size_t nwork = drm_measure_adjoint_work_size(N, MM, K), nw2 = drm_drme_work_size(N, MM, K) + drm_ellipsoid_work_size(MM, N);
  uint64_t seed = 99;
  int kind, i, j, p;
  (void)state;
  if (nw2 > nwork) nwork = nw2;
  work = malloc(nwork * sizeof(double));
  assert_non_null(work);
  fill_random(&seed, N * N, R);
  for (j = 0; j < N; ++j)
    for (i = 0; i < N; ++i) {
      double v = i == j ? N : 0.0;
      for (p = 0; p < N; ++p) v += R[i + p * N] * R[j + p * N];
      M[i + j * N] = v;
    }
  fill_random(&seed, MM * N, Jj);
  fill_random(&seed, K * N, Jn);
  fill_random(&seed, N * N, dM);
  for (j = 0; j < N; ++j)
    for (i = 0; i < j; ++i) dM[i + j * N] = dM[j + i * N];
  fill_random(&seed, MM * N, dJj);
  fill_random(&seed, K * N, dJn);
  for (kind = DRM_MEASURE_DMM; kind <= DRM_MEASURE_DRMM; ++kind) {
    drm_ellipsoid e;
    double want = 0.0, d1, d2, h = 1e-4, f[4];
    int t;
    assert_int_equal(drm_measure_adjoint(kind, N, MM, K, M, Jj, Jn, 1e-9, Mb, Jjb, Jnb, &e, work, nwork), DRM_OK);
    assert_int_equal(e.rank, 2 + (kind != DRM_MEASURE_RMM || MM <= N - K ? 1 : 0));
    for (i = 0; i < N * N; ++i) want += Mb[i] * dM[i];
    for (i = 0; i < MM * N; ++i) want += Jjb[i] * dJj[i];
    if (kind != DRM_MEASURE_DMM)
      for (i = 0; i < K * N; ++i) want += Jnb[i] * dJn[i];
    /* Richardson on central differences along (dM, dJj, dJn) */
    for (t = 0; t < 4; ++t) {
      double sgn = (t % 2) ? -1.0 : 1.0, step = (t < 2 ? h : h / 2) * sgn;
      for (i = 0; i < N * N; ++i) Mp[i] = M[i] + step * dM[i];
      for (i = 0; i < MM * N; ++i) Jjp[i] = Jj[i] + step * dJj[i];
      for (i = 0; i < K * N; ++i) Jnp[i] = Jn[i] + step * dJn[i];
      f[t] = measure_of_matrices(kind, N, MM, K, Mp, Jjp, Jnp, work, nwork);
    }
    d1 = (f[0] - f[1]) / (2 * h);
    d2 = (f[2] - f[3]) / h;
    assert_true(fabs(want - (4 * d2 - d1) / 3) < 1e-8 * fabs(want));
    assert_true(fabs(e.measure - measure_of_matrices(kind, N, MM, K, M, Jj, Jn, work, nwork)) < 1e-13 * e.measure);
  }
  free(work);
}

static void test_gradient_methods_agree(void **state) {
  const drm_model *m = &drm_model_manipulator;
  drm_map_spec sp = arm_spec(m);
  drm_data wk;
  size_t nb = drm_data_work_size(m), nwork = drm_gradient_work_size(m, &sp);
  double *buf = malloc(nb * sizeof(double));
  double *work = malloc(nwork * sizeof(double)), q[4] = {-0.6, 1.2, -1.1, 1.0}, g[4][4], gv[4];
  int kind, meth, i;
  (void)state;
  assert_non_null(buf);
  assert_non_null(work);
  assert_int_equal(drm_data_init(&wk, m, buf, nb), DRM_OK);
  for (kind = DRM_MEASURE_DMM; kind <= DRM_MEASURE_DRMM; ++kind) {
    drm_ellipsoid e;
    double scale = 0.0;
    for (meth = DRM_GRADIENT_AUTO; meth <= DRM_GRADIENT_CENTRAL; ++meth)
      assert_int_equal(drm_measure_gradient(m, &wk, &sp, kind, meth, q, g[meth], gv, &e, work, nwork), DRM_OK);
    for (i = 0; i < 4; ++i) scale = fmax(scale, fabs(g[DRM_GRADIENT_REVERSE][i]));
    assert_true(max_abs_diff(4, g[DRM_GRADIENT_AUTO], g[DRM_GRADIENT_REVERSE]) == 0.0);
    assert_true(max_abs_diff(4, g[DRM_GRADIENT_FORWARD], g[DRM_GRADIENT_REVERSE]) < 1e-12 * scale);
    assert_true(max_abs_diff(4, g[DRM_GRADIENT_CENTRAL], g[DRM_GRADIENT_REVERSE]) < 1e-6 * scale);
    /* turning the whole arm (q1) changes no measure of x y rows */
    assert_true(fabs(g[DRM_GRADIENT_REVERSE][0]) < 1e-12 * scale);
    for (i = 0; i < 4; ++i) assert_true(fabs(gv[i] - e.volume / e.measure * g[DRM_GRADIENT_CENTRAL][i]) <= 1e-14 * fabs(gv[i]) + 1e-300);
  }
  free(work);
  free(buf);
}

static void test_gradient_refuses_bad_arguments(void **state) {
  const drm_model *m = &drm_model_manipulator;
  drm_map_spec sp = arm_spec(m), bad;
  drm_data wk;
  size_t nb = drm_data_work_size(m), nwork = drm_gradient_work_size(m, &sp), na = drm_measure_adjoint_work_size(4, 2, 2);
  double *buf = malloc(nb * sizeof(double));
  double *work = malloc((nwork > na ? nwork : na) * sizeof(double)), q[4] = {-0.6, 1.2, -1.1, 1.0}, g[4];
  double M[16], J[6 * 4 * 4], Jj[8], Jn[8], A[8], s[2], *out[2];
  const double *in[1];
  drm_ellipsoid e;
  int i, j;
  (void)state;
  assert_non_null(buf);
  assert_non_null(work);
  assert_int_equal(drm_data_init(&wk, m, buf, nb), DRM_OK);
  assert_int_equal(drm_measure_gradient(NULL, &wk, &sp, 2, 0, q, g, NULL, NULL, work, nwork), DRM_ERR_NULL);
  assert_int_equal(drm_measure_gradient(m, &wk, &sp, 2, 0, q, NULL, NULL, NULL, work, nwork), DRM_ERR_NULL);
  assert_int_equal(drm_measure_gradient(m, &wk, &sp, 3, 0, q, g, NULL, NULL, work, nwork), DRM_ERR_DOMAIN);
  assert_int_equal(drm_measure_gradient(m, &wk, &sp, 2, 4, q, g, NULL, NULL, work, nwork), DRM_ERR_DOMAIN);
  assert_int_equal(drm_measure_gradient(m, &wk, &sp, 2, 0, q, g, NULL, NULL, work, nwork - 1), DRM_ERR_WORKSPACE);
  bad = sp;
  bad.point_j = 9;
  assert_int_equal(drm_gradient_work_size(m, &bad), 0);
  assert_int_equal(drm_measure_gradient(m, &wk, &bad, 2, 0, q, g, NULL, NULL, work, nwork), DRM_ERR_DIM);
  bad = sp;
  bad.rtol = 1.0;
  assert_int_equal(drm_measure_gradient(m, &wk, &bad, 2, 0, q, g, NULL, NULL, work, nwork), DRM_ERR_DOMAIN);
  q[2] = NAN;
  assert_int_equal(drm_measure_gradient(m, &wk, &sp, 2, 0, q, g, NULL, NULL, work, nwork), DRM_ERR_NONFINITE);
  q[2] = -1.1;
  /* rtol at s2 / s1: the rank is ambiguous, no gradient */
  in[0] = q;
  out[0] = M;
  out[1] = J;
  assert_int_equal(drm_kernel_eval(m, &wk, drm_find_kernel(m, DRM_KERNEL_MASS_JACOBIANS, -1), in, out), DRM_OK);
  for (j = 0; j < 4; ++j)
    for (i = 0; i < 2; ++i) {
      Jj[i + 2 * j] = J[6 * sp.point_j + i + 24 * j];
      Jn[i + 2 * j] = J[6 * sp.point_n + i + 24 * j];
    }
  assert_int_equal(drm_drme_matrix(4, 2, 2, M, Jj, Jn, NULL, NULL, NULL, 1e-9, A, NULL, NULL, work, na), DRM_OK);
  assert_int_equal(drm_ellipsoid_analyze(2, 4, A, 1e-9, s, NULL, NULL, work, na), DRM_OK);
  assert_int_equal(drm_measure_adjoint(2, 4, 2, 2, M, Jj, Jn, s[1] / s[0], NULL, NULL, NULL, &e, work, na),
                   DRM_ERR_RANK_CHANGE);
  bad = sp;
  bad.rtol = s[1] / s[0];
  assert_int_equal(drm_measure_gradient(m, &wk, &bad, 2, 0, q, g, NULL, NULL, work, nwork), DRM_ERR_RANK_CHANGE);
  assert_int_equal(drm_measure_adjoint(2, 4, 2, 2, M, Jj, Jn, 0.1 * s[1] / s[0], NULL, NULL, NULL, &e, work, na), DRM_OK);
  assert_int_equal(e.rank, 2);
  assert_int_equal(drm_measure_adjoint(2, 4, 2, 2, M, Jj, NULL, 1e-9, NULL, NULL, NULL, &e, work, na), DRM_ERR_NULL);
  assert_int_equal(drm_measure_adjoint(0, 4, 2, 2, M, Jj, NULL, 1e-9, NULL, NULL, NULL, &e, work, na), DRM_OK);
  assert_int_equal(drm_measure_adjoint(1, 4, 2, 2, NULL, Jj, Jn, 1e-9, NULL, NULL, NULL, &e, work, na), DRM_OK);
  assert_int_equal(drm_measure_adjoint(-1, 4, 2, 2, M, Jj, Jn, 1e-9, NULL, NULL, NULL, &e, work, na), DRM_ERR_DOMAIN);
  assert_int_equal(drm_measure_adjoint(2, 0, 2, 2, M, Jj, Jn, 1e-9, NULL, NULL, NULL, &e, work, na), DRM_ERR_DIM);
  assert_int_equal(drm_measure_adjoint(2, 4, 2, 2, M, Jj, Jn, 1e-9, NULL, NULL, NULL, &e, work, na - 1),
                   DRM_ERR_WORKSPACE);
  M[5] = INFINITY;
  assert_int_equal(drm_measure_adjoint(2, 4, 2, 2, M, Jj, Jn, 1e-9, NULL, NULL, NULL, &e, work, na), DRM_ERR_NONFINITE);
  free(work);
  free(buf);
}

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_adjoint_is_the_derivative),
      cmocka_unit_test(test_gradient_methods_agree),
      cmocka_unit_test(test_gradient_refuses_bad_arguments),
  };
  return cmocka_run_group_tests(tests, NULL, NULL);
}
