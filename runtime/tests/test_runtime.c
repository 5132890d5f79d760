/* test_runtime.c: cmocka unit tests of the C runtime, with no Python anywhere.
 * Oracles: algebraic identities (reconstruction, orthonormality, Moore-Penrose), closed forms
 * of the planar arm, and the status of every bad input. */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include <cmocka.h>

#include "drm.h"
#include "manipulator_model.h"
#include "manipulator_paper_model.h"

#define TOL 1e-12
#define PI 3.14159265358979323846

static double lcg_state_next(uint64_t *s) {
  *s = *s * 6364136223846793005ULL + 1442695040888963407ULL;
  return (double)(*s >> 11) / 9007199254740992.0 * 2.0 - 1.0;
}

static void fill_random(uint64_t *s, size_t count, double *x) {
  size_t i;
  for (i = 0; i < count; ++i) x[i] = lcg_state_next(s);
}

/* C (r x c) = A (r x s) B (s x c), column-major */
static void mm(int r, int s, int c, const double *A, const double *B, double *C) {
  int i, j, p;
  for (j = 0; j < c; ++j)
    for (i = 0; i < r; ++i) {
      double v = 0.0;
      for (p = 0; p < s; ++p) v += A[i + p * r] * B[p + j * s];
      C[i + j * r] = v;
    }
}

static double max_abs_diff(size_t count, const double *a, const double *b) {
  size_t i;
  double d = 0.0;
  for (i = 0; i < count; ++i)
    if (fabs(a[i] - b[i]) > d) d = fabs(a[i] - b[i]);
  return d;
}

static void assert_orthonormal_columns(int r, int c, const double *Q) {
  int i, j, p;
  for (i = 0; i < c; ++i)
    for (j = 0; j < c; ++j) {
      double v = 0.0;
      for (p = 0; p < r; ++p) v += Q[p + i * r] * Q[p + j * r];
      assert_true(fabs(v - (i == j ? 1.0 : 0.0)) < 1e-12);
    }
}

static void test_status_messages(void **state) {
  (void)state;
  assert_string_equal(drm_status_message(DRM_OK), "ok");
  assert_string_equal(drm_status_message(DRM_ERR_NOT_FOUND), "no such kernel or point in the model");
  assert_string_equal(drm_status_message(1), "unknown status");
  assert_string_equal(drm_status_message(-10), "unknown status");
  assert_string_equal(drm_status_message(-2147483647 - 1), "unknown status");
}

static void test_cholesky(void **state) {
  double A[9] = {4, 2, 0.4, 2, 5, 1, 0.4, 1, 3}, L[9], X[3], B[3] = {1, 2, 3}, AX[3];
  double notspd[4] = {1, 2, 2, 1};
  (void)state;
  assert_int_equal(drm_cholesky(3, A, L), DRM_OK);
  memcpy(X, B, sizeof X);
  assert_int_equal(drm_cholesky_solve(3, L, 1, X), DRM_OK);
  mm(3, 3, 1, A, X, AX);
  assert_true(max_abs_diff(3, AX, B) < TOL);
  assert_int_equal(drm_cholesky(2, notspd, L), DRM_ERR_NOT_SPD);
  assert_int_equal(drm_cholesky(0, A, L), DRM_ERR_DIM);
  assert_int_equal(drm_cholesky(3, NULL, L), DRM_ERR_NULL);
  A[1] = NAN;
  assert_int_equal(drm_cholesky(3, A, L), DRM_ERR_NONFINITE);
}

static void check_svd(int m, int n, const double *A) {
  int p = m < n ? m : n, i, j;
  size_t nw = drm_svd_work(m, n);
  double *U = malloc(sizeof(double) * (size_t)m * p), *s = malloc(sizeof(double) * p);
  double *V = malloc(sizeof(double) * (size_t)n * p), *w = malloc(sizeof(double) * nw);
  double *US = malloc(sizeof(double) * (size_t)m * p), *R = malloc(sizeof(double) * (size_t)m * n);
  double *Vt = malloc(sizeof(double) * (size_t)p * n);
  assert_int_equal(drm_svd(m, n, A, U, s, V, w, nw), DRM_OK);
  for (i = 0; i + 1 < p; ++i) assert_true(s[i] >= s[i + 1]);
  for (j = 0; j < p; ++j)
    for (i = 0; i < m; ++i) US[i + j * m] = U[i + j * m] * s[j];
  for (j = 0; j < n; ++j)
    for (i = 0; i < p; ++i) Vt[i + j * p] = V[j + i * n];
  mm(m, p, n, US, Vt, R);
  assert_true(max_abs_diff((size_t)m * n, R, A) < 1e-12);
  assert_orthonormal_columns(m, p, U);
  assert_orthonormal_columns(n, p, V);
  assert_int_equal(drm_svd(m, n, A, U, s, V, w, nw - 1), DRM_ERR_WORKSPACE);
  free(U), free(s), free(V), free(w), free(US), free(R), free(Vt);
}

static void test_svd_shapes_and_rank_deficiency(void **state) {
  uint64_t seed = 42;
  double A[6 * 6], a[6], b[6];
  int m, n, i, j;
  (void)state;
  for (m = 1; m <= 6; ++m)
    for (n = 1; n <= 6; ++n) {
      fill_random(&seed, (size_t)m * n, A);
      check_svd(m, n, A);
      /* rank one: outer product, then the zero matrix */
      fill_random(&seed, (size_t)m, a);
      fill_random(&seed, (size_t)n, b);
      for (j = 0; j < n; ++j)
        for (i = 0; i < m; ++i) A[i + j * m] = a[i] * b[j];
      check_svd(m, n, A);
      memset(A, 0, sizeof A);
      check_svd(m, n, A);
    }
}

static void test_pinv_moore_penrose(void **state) {
  uint64_t seed = 7;
  double A[4 * 6], X[6 * 4], AX[4 * 4], XA[6 * 6], T1[4 * 6], T2[6 * 4], w[512];
  int rank, i, j, m = 4, n = 6;
  (void)state;
  fill_random(&seed, (size_t)m * n, A);
  for (j = 0; j < n; ++j) A[3 + j * m] = A[0 + j * m] + A[1 + j * m]; /* rank 3 */
  assert_true(drm_pinv_work(m, n) <= sizeof w / sizeof w[0]);
  assert_int_equal(drm_pinv(m, n, A, 1e-10, X, &rank, w, sizeof w / sizeof w[0]), DRM_OK);
  assert_int_equal(rank, 3);
  mm(m, n, m, A, X, AX);
  mm(n, m, n, X, A, XA);
  mm(m, m, n, AX, A, T1);
  mm(n, m, m, X, AX, T2);
  assert_true(max_abs_diff((size_t)m * n, T1, A) < 1e-12);
  assert_true(max_abs_diff((size_t)m * n, T2, X) < 1e-12);
  for (i = 0; i < m; ++i)
    for (j = 0; j < m; ++j) assert_true(fabs(AX[i + j * m] - AX[j + i * m]) < 1e-12);
  for (i = 0; i < n; ++i)
    for (j = 0; j < n; ++j) assert_true(fabs(XA[i + j * n] - XA[j + i * n]) < 1e-12);
  assert_int_equal(drm_pinv(m, n, A, 1.0, X, &rank, w, 512), DRM_ERR_DOMAIN);
  assert_int_equal(drm_pinv(m, n, A, NAN, X, &rank, w, 512), DRM_ERR_DOMAIN);
}

/* one workspace for a model, freed by the caller */
static void *work_for(const drm_model *m, drm_work *wk) {
  size_t nb = drm_work_size(m);
  void *buf = malloc(nb);
  assert_non_null(buf);
  assert_int_equal(drm_work_init(wk, m, buf, nb), DRM_OK);
  return buf;
}

static void test_kernels_against_closed_form(void **state) {
  const drm_model *m = drm_model_manipulator_get();
  drm_work wk;
  void *buf = work_for(m, &wk);
  double q[4] = {0.3, -0.7, 1.1, 0.4}, P[12], th = 0.0, x = 0.0, y = 0.0;
  const double *in[1];
  double *out[1];
  int k = drm_find_kernel(m, DRM_KERNEL_POINT_POSITIONS, -1), i;
  (void)state;
  assert_true(k >= 0);
  in[0] = q;
  out[0] = P;
  assert_int_equal(drm_kernel_eval(m, &wk, k, in, out), DRM_OK);
  for (i = 0; i < 4; ++i) {
    th += q[i];
    x += 0.3 * cos(th);
    y += 0.3 * sin(th);
    assert_true(fabs(P[3 * i] - x) < TOL && fabs(P[3 * i + 1] - y) < TOL && P[3 * i + 2] == 0.0);
  }
  assert_int_equal(m->nv, 4);
  assert_int_equal(drm_find_point(m, "tip4"), 3);
  assert_int_equal(drm_find_point(m, "nope"), DRM_ERR_NOT_FOUND);
  assert_int_equal(drm_find_kernel(m, DRM_KERNEL_JACOBIAN, 99), DRM_ERR_NOT_FOUND);
  /* bad inputs get statuses */
  assert_int_equal(drm_kernel_eval(m, &wk, -1, in, out), DRM_ERR_NOT_FOUND);
  assert_int_equal(drm_kernel_eval(m, &wk, m->nkernels, in, out), DRM_ERR_NOT_FOUND);
  assert_int_equal(drm_kernel_eval(m, NULL, k, in, out), DRM_ERR_NULL);
  q[2] = INFINITY;
  assert_int_equal(drm_kernel_eval(m, &wk, k, in, out), DRM_ERR_NONFINITE);
  assert_int_equal(drm_work_init(&wk, m, buf, 1), DRM_ERR_WORKSPACE);
  free(buf);
}

/* M symmetric and positive definite, and h(q, 0) = 0 (the Python oracles check the rest) */
static void test_dynamics_basic_properties(void **state) {
  const drm_model *m = drm_model_manipulator_paper_get();
  drm_work wk;
  void *buf = work_for(m, &wk);
  double q[4] = {0.1, 0.9, -0.4, 1.3}, qd[4] = {0}, M[16], L[16], h[4];
  const double *in2[2];
  double *out[1];
  int i, j;
  (void)state;
  in2[0] = q;
  in2[1] = qd;
  out[0] = M;
  assert_int_equal(drm_kernel_eval(m, &wk, drm_find_kernel(m, DRM_KERNEL_MASS_MATRIX, -1), in2, out), DRM_OK);
  for (i = 0; i < 4; ++i)
    for (j = 0; j < 4; ++j) assert_true(fabs(M[i + 4 * j] - M[j + 4 * i]) < 1e-15);
  assert_int_equal(drm_cholesky(4, M, L), DRM_OK);
  out[0] = h;
  assert_int_equal(drm_kernel_eval(m, &wk, drm_find_kernel(m, DRM_KERNEL_BIAS, -1), in2, out), DRM_OK);
  for (i = 0; i < 4; ++i) assert_true(fabs(h[i]) < 1e-15);
  free(buf);
}

/* A_j's defining property: B (I - B+ B) = 0, so J_n M^-1 A-direction torques leave the hand */
static void test_drm_null_space_property(void **state) {
  const drm_model *m = drm_model_manipulator_get();
  drm_work wk;
  void *buf = work_for(m, &wk);
  double q[4] = {-1.0, 2.0, -1.9, 1.8}, M[16], F2[24], F4[24], J2[8], J4[8], A[8], R[8], Mi[16], L[16];
  double B[8], P[16], BP[8], w[2048];
  const double *in[1];
  double *out[1];
  int i, j, rb;
  drm_ellipsoid e;
  double s[2];
  (void)state;
  in[0] = q;
  out[0] = M;
  assert_int_equal(drm_kernel_eval(m, &wk, drm_find_kernel(m, DRM_KERNEL_MASS_MATRIX, -1), in, out), DRM_OK);
  out[0] = F2;
  assert_int_equal(drm_kernel_eval(m, &wk, drm_find_kernel(m, DRM_KERNEL_JACOBIAN, 1), in, out), DRM_OK);
  out[0] = F4;
  assert_int_equal(drm_kernel_eval(m, &wk, drm_find_kernel(m, DRM_KERNEL_JACOBIAN, 3), in, out), DRM_OK);
  for (j = 0; j < 4; ++j)
    for (i = 0; i < 2; ++i) {
      J2[i + 2 * j] = F2[i + 6 * j];
      J4[i + 2 * j] = F4[i + 6 * j];
    }
  /* link 2's tip does not depend on joints 3 and 4 (the paper's zero block) */
  for (i = 0; i < 6; ++i) assert_true(F2[i + 6 * 2] == 0.0 && F2[i + 6 * 3] == 0.0);
  assert_true(drm_drm_work(4, 2, 2) <= 2048);
  assert_int_equal(drm_drm_matrix(4, 2, 2, M, J2, J4, NULL, NULL, NULL, 1e-9, A, NULL, &rb, w, 2048), DRM_OK);
  assert_int_equal(rb, 2);
  /* B = J4 M^-1 through an explicit inverse, an independent route */
  assert_int_equal(drm_cholesky(4, M, L), DRM_OK);
  for (j = 0; j < 4; ++j)
    for (i = 0; i < 4; ++i) Mi[i + 4 * j] = (i == j) ? 1.0 : 0.0;
  assert_int_equal(drm_cholesky_solve(4, L, 4, Mi), DRM_OK);
  mm(2, 4, 4, J4, Mi, B);
  assert_int_equal(drm_nullspace_projector(2, 4, B, 1e-9, P, &rb, w, 2048), DRM_OK);
  mm(2, 4, 4, B, P, BP);
  for (i = 0; i < 8; ++i) assert_true(fabs(BP[i]) < 1e-12);
  assert_int_equal(drm_rme_matrix(4, 2, 2, J2, J4, 1e-9, R, &rb, w, 2048), DRM_OK);
  assert_int_equal(drm_ellipsoid_analyze(2, 4, A, 1e-9, s, NULL, &e, w, 2048), DRM_OK);
  assert_int_equal(e.rank, 2);
  assert_true(fabs(e.measure - s[0] * s[1]) < 1e-15 * e.measure + 1e-300);
  assert_true(fabs(e.volume - PI * s[0] * s[1]) < 1e-12 * e.volume);
  /* short workspace, bad tolerance, non-SPD M */
  assert_int_equal(drm_drm_matrix(4, 2, 2, M, J2, J4, NULL, NULL, NULL, 1e-9, A, NULL, &rb, w, 3), DRM_ERR_WORKSPACE);
  assert_int_equal(drm_drm_matrix(4, 2, 2, M, J2, J4, NULL, NULL, NULL, -1.0, A, NULL, &rb, w, 2048), DRM_ERR_DOMAIN);
  M[0] = -1.0;
  assert_int_equal(drm_drm_matrix(4, 2, 2, M, J2, J4, NULL, NULL, NULL, 1e-9, A, NULL, &rb, w, 2048), DRM_ERR_NOT_SPD);
  free(buf);
}

static void test_map_finds_the_paper_peaks(void **state) {
  const drm_model *models[2];
  int which;
  (void)state;
  models[0] = drm_model_manipulator_get();
  models[1] = drm_model_manipulator_paper_get();
  for (which = 0; which < 2; ++which) {
    const drm_model *m = models[which];
    drm_work wk;
    void *buf = work_for(m, &wk);
    drm_map_spec spec;
    int count = 179 * 179, a, b, c, best_d = 0, best_r = 0, failed;
    double *Q = malloc(sizeof(double) * 4 * (size_t)count), *drmm = malloc(sizeof(double) * count);
    double *rmm = malloc(sizeof(double) * count), *w;
    size_t nw;
    memset(&spec, 0, sizeof spec);
    spec.point_j = 1;
    spec.point_n = 3;
    spec.m = spec.k = 2;
    spec.rows_j[0] = spec.rows_n[0] = 0;
    spec.rows_j[1] = spec.rows_n[1] = 1;
    spec.rtol = 1e-9;
    nw = drm_map_work(m, &spec);
    w = malloc(sizeof(double) * nw);
    for (a = 0; a < 179; ++a)
      for (b = 0; b < 179; ++b) {
        double q2 = (a + 1) * PI / 180.0, q4 = (b + 1) * PI / 180.0;
        double *q = Q + 4 * (size_t)(a * 179 + b);
        q[0] = -q2 / 2.0, q[1] = q2, q[2] = -(q2 + q4) / 2.0, q[3] = q4;
      }
    assert_int_equal(drm_reconfiguration_map(m, &wk, &spec, count, Q, drmm, rmm, NULL, NULL, NULL, NULL, &failed, w,
                                             nw),
                     DRM_OK);
    for (c = 1; c < count; ++c) {
      if (drmm[c] > drmm[best_d]) best_d = c;
      if (rmm[c] > rmm[best_r]) best_r = c;
    }
    assert_int_equal(best_r / 179 + 1, 90);
    assert_int_equal(best_r % 179 + 1, 90);
    if (which == 1) {
      assert_int_equal(best_d / 179 + 1, 118);
      assert_int_equal(best_d % 179 + 1, 141);
    }
    /* a NaN in the middle stops the map there with a status */
    Q[4 * 100 + 2] = NAN;
    assert_int_equal(drm_reconfiguration_map(m, &wk, &spec, count, Q, drmm, rmm, NULL, NULL, NULL, NULL, &failed, w,
                                             nw),
                     DRM_ERR_NONFINITE);
    assert_int_equal(failed, 100);
    spec.rows_j[0] = 6;
    assert_int_equal(drm_map_work(m, &spec), 0);
    free(Q), free(drmm), free(rmm), free(w), free(buf);
  }
}

static void test_volumes_reach_drmsi(void **state) {
  double s[3] = {2.0, 0.5, 0.25}, v, A[4] = {1, 0, 0, 2}, d[2] = {0.6, 0.8}, r, wts[2] = {1, 10}, vols[2] = {3, 4};
  (void)state;
  assert_int_equal(drm_ellipsoid_volume(1, s, &v), DRM_OK);
  assert_true(fabs(v - 4.0) < TOL);
  assert_int_equal(drm_ellipsoid_volume(2, s, &v), DRM_OK);
  assert_true(fabs(v - PI) < TOL);
  assert_int_equal(drm_ellipsoid_volume(3, s, &v), DRM_OK);
  assert_true(fabs(v - 4.0 / 3.0 * PI * 0.25) < TOL);
  assert_int_equal(drm_ellipsoid_volume(0, NULL, &v), DRM_OK);
  assert_true(v == 0.0);
  assert_int_equal(drm_reach(2, 2, A, d, &r), DRM_OK);
  assert_true(fabs(r - sqrt(0.36 + 2.56)) < TOL);
  d[0] = 1.0;
  assert_int_equal(drm_reach(2, 2, A, d, &r), DRM_ERR_DOMAIN);
  assert_int_equal(drm_drmsi(2, wts, vols, &v), DRM_OK);
  assert_true(v == 43.0);
  assert_int_equal(drm_drmsi(0, wts, vols, &v), DRM_ERR_DIM);
}

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_status_messages),
      cmocka_unit_test(test_cholesky),
      cmocka_unit_test(test_svd_shapes_and_rank_deficiency),
      cmocka_unit_test(test_pinv_moore_penrose),
      cmocka_unit_test(test_kernels_against_closed_form),
      cmocka_unit_test(test_dynamics_basic_properties),
      cmocka_unit_test(test_drm_null_space_property),
      cmocka_unit_test(test_map_finds_the_paper_peaks),
      cmocka_unit_test(test_volumes_reach_drmsi),
  };
  return cmocka_run_group_tests(tests, NULL, NULL);
}
