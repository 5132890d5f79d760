/* test_measures.c: cmocka tests of runtime/measures.c: the DME, RME and DRM matrices and the
 * offset by their definitions, the ellipsoids, reach and DRMSI, the reconfiguration map on the
 * planar arms (the paper's peaks), overflow as a status, every bad argument (the fuzzers'
 * findings are regressions here) and the workspace bound status.h promises. */
#include "test_common.h"
#include "gradient.h"
#include "linalg.h"
#include "manipulator_model.h"
#include "manipulator_paper_model.h"
#include "map.h"
#include "measures.h"

/* A_j's defining property: B (I - B+ B) = 0, so J_n M^-1 A-direction torques leave the hand */
static void test_drm_null_space_property(void **state) {
  const drm_model *m = drm_model_manipulator_get();
  drm_data wk;
  double *buf = work_for(m, &wk);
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
  assert_true(drm_drme_work_size(4, 2, 2) <= 2048);
  assert_int_equal(drm_drme_matrix(4, 2, 2, M, J2, J4, NULL, NULL, NULL, 1e-9, A, NULL, &rb, w, 2048), DRM_OK);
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
  assert_int_equal(drm_drme_matrix(4, 2, 2, M, J2, J4, NULL, NULL, NULL, 1e-9, A, NULL, &rb, w, 3), DRM_ERR_WORKSPACE);
  assert_int_equal(drm_drme_matrix(4, 2, 2, M, J2, J4, NULL, NULL, NULL, -1.0, A, NULL, &rb, w, 2048), DRM_ERR_DOMAIN);
  M[0] = -1.0;
  assert_int_equal(drm_drme_matrix(4, 2, 2, M, J2, J4, NULL, NULL, NULL, 1e-9, A, NULL, &rb, w, 2048), DRM_ERR_NOT_SPD);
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
    drm_data wk;
    double *buf = work_for(m, &wk);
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
    nw = drm_map_work_size(m, &spec);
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
    assert_int_equal(drm_map_work_size(m, &spec), 0);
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

/* finite inputs whose results do not fit a double get DRM_ERR_OVERFLOW, never Inf or NaN with
 * DRM_OK; tiny and huge inputs whose results do fit are exact (fuzz_measures: a volume with
 * semi-axes (1e308, 2.8, 0) gave NaN with DRM_OK) */
static void test_overflow_is_a_status(void **state) {
  const drm_model *m = drm_model_manipulator_get();
  drm_data wk;
  double *buf = work_for(m, &wk);
  double s3[3] = {1e308, 2.8, 0.0}, v, big[3] = {1e300, 1e300, 1e300}, ones[DRM_MAX_DIM];
  double A[6] = {3.0, 0.0, 0.0, 0.0, 4.0, 0.0}, As[6], U[6], s[2], V[4], X[6], w[64], r;
  double full[4] = {1.5e308, 1.5e308, 1.5e308, 1.5e308}, sub[1] = {1e-310}, row[2] = {1e300, 1e300}, d1[1] = {1.0};
  double wts[1] = {1e200}, vols[1] = {1e200}, M[4] = {1e-300, 0.0, 0.0, 1e-300}, J[2] = {1e300, 1e300}, E[2];
  double q[4] = {0.3, 0.3, 0.3, 0.3}, qd[4] = {1e200, 1e200, 1e200, 1e200}, h[4];
  const double *in[2];
  double *out[1];
  drm_ellipsoid e;
  int i, rank;
  double scales[4] = {1e-300, 1e-200, 1e200, 1e300};
  (void)state;
  assert_int_equal(drm_ellipsoid_volume(3, s3, &v), DRM_OK);
  assert_true(v == 0.0);
  assert_int_equal(drm_ellipsoid_volume(3, big, &v), DRM_ERR_OVERFLOW);
  for (i = 0; i < DRM_MAX_DIM; ++i) ones[i] = 1.0;
  /* the unit 400-ball: pi^200 / 200! = 4.4e-276, past tgamma's range */
  assert_int_equal(drm_ellipsoid_volume(400, ones, &v), DRM_OK);
  assert_true(fabs(log(v) - (200.0 * log(PI) - lgamma(201.0))) < 1e-9);
  assert_int_equal(drm_ellipsoid_volume(DRM_MAX_DIM, ones, &v), DRM_OK);
  assert_true(v == 0.0); /* 1e-700 rounds to zero */
  /* the SVD is exact at any scale */
  for (i = 0; i < 4; ++i) {
    int j;
    for (j = 0; j < 6; ++j) As[j] = A[j] * scales[i];
    assert_int_equal(drm_svd(3, 2, As, U, s, V, w, 64), DRM_OK);
    assert_true(fabs(s[0] / scales[i] - 4.0) < 1e-14 && fabs(s[1] / scales[i] - 3.0) < 1e-14);
    assert_int_equal(drm_ellipsoid_analyze(3, 2, As, 1e-9, s, NULL, &e, w, 64), i < 2 ? DRM_OK : DRM_ERR_OVERFLOW);
  }
  assert_int_equal(drm_svd(2, 2, full, U, s, V, w, 64), DRM_ERR_OVERFLOW); /* s1 = 3e308 */
  assert_int_equal(drm_pinv(1, 1, sub, 0.0, X, &rank, w, 64), DRM_ERR_OVERFLOW); /* 1 / 1e-310 */
  assert_int_equal(drm_reach(1, 2, row, d1, &r), DRM_OK);
  assert_true(fabs(r / 1e300 - sqrt(2.0)) < 1e-15);
  assert_int_equal(drm_drmsi(1, wts, vols, &v), DRM_ERR_OVERFLOW);
  assert_int_equal(drm_dme_matrix(2, 1, M, J, E, w, 64), DRM_ERR_OVERFLOW);
  /* a kernel: h ~ qd^2 overflows for finite qd */
  in[0] = q, in[1] = qd, out[0] = h;
  assert_int_equal(drm_kernel_eval(m, &wk, drm_find_kernel(m, DRM_KERNEL_BIAS, -1), in, out), DRM_ERR_OVERFLOW);
  free(buf);
}

/* required NULL pointers, dimensions out of range and short workspaces, for every measure */
static void test_measures_refuse_bad_arguments(void **state) {
  double M[9] = {2, 0, 0, 0, 2, 0, 0, 0, 2}, J[6] = {1, 0, 0, 1, 1, 1}, Jn[3] = {1, 0, 1}, out[9], w[512], o[2];
  /* every entry set: a finiteness check may read all of a vector, past a NaN */
  double v[2] = {0.0, 0.0};
  size_t nd = drm_dme_work_size(3, 2), nr = drm_rme_work_size(3, 2, 1), nm = drm_drme_work_size(3, 2, 1), ne = drm_ellipsoid_work_size(2, 3);
  drm_ellipsoid e;
  int dims[3] = {0, -1, DRM_MAX_DIM + 1}, i;
  (void)state;
  assert_true(nd <= 512 && nr <= 512 && nm <= 512 && ne <= 512);
  assert_int_equal(drm_dme_matrix(3, 2, M, J, out, w, nd), DRM_OK);
  assert_int_equal(drm_dme_matrix(3, 2, M, J, out, w, nd - 1), DRM_ERR_WORKSPACE);
  assert_int_equal(drm_dme_matrix(3, 2, NULL, J, out, w, nd), DRM_ERR_NULL);
  assert_int_equal(drm_rme_matrix(3, 2, 1, J, Jn, 1e-9, out, NULL, w, nr), DRM_OK);
  assert_int_equal(drm_rme_matrix(3, 2, 1, J, Jn, 1e-9, out, NULL, w, nr - 1), DRM_ERR_WORKSPACE);
  assert_int_equal(drm_rme_matrix(3, 2, 1, J, NULL, 1e-9, out, NULL, w, nr), DRM_ERR_NULL);
  assert_int_equal(drm_rme_matrix(3, 2, 1, J, Jn, -1.0, out, NULL, w, nr), DRM_ERR_DOMAIN);
  assert_int_equal(drm_drme_matrix(3, 2, 1, M, J, Jn, NULL, NULL, NULL, 1e-9, out, NULL, NULL, w, nm), DRM_OK);
  assert_int_equal(drm_drme_matrix(3, 2, 1, M, J, Jn, NULL, NULL, NULL, 1e-9, out, NULL, NULL, w, nm - 1),
                   DRM_ERR_WORKSPACE);
  /* the offset needs its three vectors */
  assert_int_equal(drm_drme_matrix(3, 2, 1, M, J, Jn, v, NULL, v, 1e-9, out, o, NULL, w, nm), DRM_ERR_NULL);
  v[0] = NAN;
  assert_int_equal(drm_drme_matrix(3, 2, 1, M, J, Jn, v, v, v, 1e-9, out, o, NULL, w, nm), DRM_ERR_NONFINITE);
  assert_int_equal(drm_ellipsoid_analyze(2, 3, J, 1e-9, v, NULL, &e, w, ne - 1), DRM_ERR_WORKSPACE);
  assert_int_equal(drm_ellipsoid_analyze(2, 3, J, 1e-9, NULL, NULL, &e, w, ne), DRM_ERR_NULL);
  assert_int_equal(drm_ellipsoid_volume(-1, v, o), DRM_ERR_DIM);
  assert_int_equal(drm_ellipsoid_volume(2, NULL, o), DRM_ERR_NULL);
  for (i = 0; i < 3; ++i) {
    int d = dims[i];
    assert_int_equal(drm_dme_work_size(d, 2), 0);
    assert_int_equal(drm_drme_work_size(3, d, 1), 0);
    assert_int_equal(drm_svd_work_size(2, d), 0);
    assert_int_equal(drm_dme_matrix(d, 2, M, J, out, w, 512), DRM_ERR_DIM);
    assert_int_equal(drm_rme_matrix(3, 2, d, J, Jn, 1e-9, out, NULL, w, 512), DRM_ERR_DIM);
    assert_int_equal(drm_drme_matrix(3, d, 1, M, J, Jn, NULL, NULL, NULL, 1e-9, out, NULL, NULL, w, 512), DRM_ERR_DIM);
    assert_int_equal(drm_ellipsoid_analyze(d, 3, J, 1e-9, v, NULL, &e, w, 512), DRM_ERR_DIM);
    assert_int_equal(drm_reach(2, d, J, v, o), DRM_ERR_DIM);
    assert_int_equal(drm_drmsi(d, v, v, o), DRM_ERR_DIM);
    assert_int_equal(drm_cholesky(d, M, out), DRM_ERR_DIM);
    assert_int_equal(drm_nullspace_projector(1, d, Jn, 1e-9, out, NULL, w, 512), DRM_ERR_DIM);
  }
}

/* DME and RME by their definitions: E M = Jj; R Jn^T = 0 and (Jj - R) in Jn's row space; the
 * DRM offset o = Jj' q' + E B+ (r_nd'' - Jn' q') */
static void test_dme_rme_offset_definitions(void **state) {
  double M[9] = {3, 1, 0.5, 1, 2, 0.2, 0.5, 0.2, 1.5}, J[6] = {1, 0.3, -0.2, 1, 0.5, 0.7}, Jn[3] = {0.4, 1, -0.6};
  double E[6], EM[6], R[6], A[6], o[2], aj[2] = {0.1, -0.2}, an[1] = {0.3}, rnd[1] = {1.0}, w[512], Bp[3], B[3];
  double L[9], X[3], z[3];
  int i, j, rank = -1;
  (void)state;
  assert_int_equal(drm_dme_matrix(3, 2, M, J, E, w, 512), DRM_OK);
  mm(2, 3, 3, E, M, EM);
  assert_true(max_abs_diff(6, EM, J) < TOL);
  assert_int_equal(drm_rme_matrix(3, 2, 1, J, Jn, 1e-9, R, &rank, w, 512), DRM_OK);
  assert_int_equal(rank, 1);
  for (i = 0; i < 2; ++i) {
    double dot = 0.0, nn = 0.0, c;
    for (j = 0; j < 3; ++j) dot += R[i + 2 * j] * Jn[j], nn += Jn[j] * Jn[j];
    assert_true(fabs(dot) < TOL);
    /* Jj - R is a multiple of Jn */
    c = 0.0;
    for (j = 0; j < 3; ++j) c += (J[i + 2 * j] - R[i + 2 * j]) * Jn[j] / nn;
    for (j = 0; j < 3; ++j) assert_true(fabs(J[i + 2 * j] - R[i + 2 * j] - c * Jn[j]) < TOL);
  }
  assert_int_equal(drm_drme_matrix(3, 2, 1, M, J, Jn, aj, an, rnd, 1e-9, A, o, &rank, w, 512), DRM_OK);
  /* B = Jn M^-1 (1 x 3), B+ = B^T / |B|^2 */
  assert_int_equal(drm_cholesky(3, M, L), DRM_OK);
  memcpy(X, Jn, sizeof X);
  assert_int_equal(drm_cholesky_solve(3, L, 1, X), DRM_OK); /* M symmetric: M^-1 Jn^T = (Jn M^-1)^T */
  {
    double nb = 0.0;
    for (j = 0; j < 3; ++j) B[j] = X[j], nb += X[j] * X[j];
    for (j = 0; j < 3; ++j) Bp[j] = B[j] / nb * (rnd[0] - an[0]);
  }
  for (j = 0; j < 3; ++j) z[j] = Bp[j];
  for (i = 0; i < 2; ++i) {
    double want = aj[i];
    for (j = 0; j < 3; ++j) want += E[i + 2 * j] * z[j];
    assert_true(fabs(o[i] - want) < TOL);
  }
}

/* a hand task with a column too small to square (fuzz_measures: Jn^T = (1, 1e-300) in R^1 was
 * kept as two directions, rank 2 and R = -Jj): the projection keeps at most n directions */
static void test_projection_with_tiny_rows(void **state) {
  double Jj[1] = {1.0}, Jn[2] = {1.0, 1e-300}, R[1], A[1], M[1] = {2.0}, w[64];
  double Jj3[3] = {1.0, 2.0, 3.0}, Jn3[6] = {1.0, 1e-300, 0.0, 0.0, 0.0, 0.0}, R3[3];
  int rank = -1;
  (void)state;
  assert_int_equal(drm_rme_matrix(1, 1, 2, Jj, Jn, 0.0, R, &rank, w, 64), DRM_OK);
  assert_int_equal(rank, 1);
  assert_true(fabs(R[0]) < TOL);
  assert_int_equal(drm_drme_matrix(1, 1, 2, M, Jj, Jn, NULL, NULL, NULL, 0.0, A, NULL, &rank, w, 64), DRM_OK);
  assert_int_equal(rank, 1);
  assert_true(fabs(A[0]) < TOL);
  /* rows (1, 0, 0) and (1e-300, 0, 0) in R^3: one direction; R = (0, 2, 3) */
  assert_int_equal(drm_rme_matrix(3, 1, 2, Jj3, Jn3, 0.0, R3, &rank, w, 64), DRM_OK);
  assert_int_equal(rank, 1);
  assert_true(fabs(R3[0]) < TOL && fabs(R3[1] - 2.0) < TOL && fabs(R3[2] - 3.0) < TOL);
}

/* status.h promises that no workspace query taking dimensions exceeds 4 (n + m + k)^2 doubles, so
 * firmware can size static buffers from the task's dimensions alone */
static void test_workspace_bound(void **state) {
  int n, m, k;
  (void)state;
  for (n = 1; n <= 48; n += 1 + n / 8)
    for (m = 1; m <= 12; ++m)
      for (k = 1; k <= 12; ++k) {
        size_t bound = 4 * (size_t)(n + m + k) * (size_t)(n + m + k);
        assert_true(drm_svd_work_size(m, n) <= bound && drm_svd_work_size(n, m) <= bound);
        assert_true(drm_pinv_work_size(m, n) <= bound && drm_pinv_work_size(k, n) <= bound);
        assert_true(drm_nullspace_projector_work_size(k, n) <= bound);
        assert_true(drm_dme_work_size(n, m) <= bound && drm_rme_work_size(n, m, k) <= bound);
        assert_true(drm_drme_work_size(n, m, k) <= bound && drm_ellipsoid_work_size(m, n) <= bound);
        assert_true(drm_measure_adjoint_work_size(n, m, k) <= bound);
      }
  assert_true(drm_drme_work_size(DRM_MAX_DIM, 6, 6) <= 4 * (size_t)(DRM_MAX_DIM + 12) * (DRM_MAX_DIM + 12));
  assert_true(drm_svd_work_size(DRM_MAX_DIM, DRM_MAX_DIM) <= 4 * (size_t)(2 * DRM_MAX_DIM) * (2 * DRM_MAX_DIM));
}

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_drm_null_space_property),
      cmocka_unit_test(test_map_finds_the_paper_peaks),
      cmocka_unit_test(test_volumes_reach_drmsi),
      cmocka_unit_test(test_overflow_is_a_status),
      cmocka_unit_test(test_measures_refuse_bad_arguments),
      cmocka_unit_test(test_dme_rme_offset_definitions),
      cmocka_unit_test(test_projection_with_tiny_rows),
      cmocka_unit_test(test_workspace_bound),
  };
  return cmocka_run_group_tests(tests, NULL, NULL);
}
