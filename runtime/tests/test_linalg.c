/* test_linalg.c: cmocka tests of runtime/linalg.c: the status messages, the finiteness check,
 * Cholesky and its solve, the SVD, the pseudo-inverse. Oracles: algebraic identities
 * (reconstruction, orthonormality, Moore-Penrose) and the status of every bad input (the
 * fuzzers' findings are regressions here). */
#include "test_common.h"
#include "internal.h"
#include "linalg.h"

static void test_status_messages(void **state) {
  (void)state;
  assert_string_equal(drm_status_message(DRM_OK), "ok");
  assert_string_equal(drm_status_message(DRM_ERR_NOT_FOUND), "no such kernel or point in the model");
  assert_string_equal(drm_status_message(1), "unknown status");
  assert_string_equal(drm_status_message(DRM_ERR_OVERFLOW), "a result overflows the range of double");
  assert_string_equal(drm_status_message(DRM_ERR_SINGULAR), "a matrix that must be invertible is singular");
  assert_string_equal(drm_status_message(DRM_ERR_OVERLAP), "an output overlaps an input or another output");
  assert_string_equal(drm_status_message(DRM_ERR_RANK_CHANGE), "a rank changes within rounding here: no gradient");
  assert_string_equal(drm_status_message(-14), "unknown status");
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
  size_t nw = drm_svd_work_size(m, n);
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
  assert_true(drm_pinv_work_size(m, n) <= sizeof w / sizeof w[0]);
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

/* a factor that drm_cholesky cannot have produced (fuzz_linalg: zero diagonal gave NaN with
 * DRM_OK), and a solve whose result overflows */
static void test_cholesky_solve_refuses_bad_factors(void **state) {
  double L[4] = {2.0, 1.0, 0.0, 0.0}, B[2] = {1.0, 2.0}, tiny[1] = {1e-200}, big[1] = {1e200};
  (void)state;
  assert_int_equal(drm_cholesky_solve(2, L, 1, B), DRM_ERR_NOT_SPD); /* L[1][1] = 0 */
  L[3] = -1.0;
  assert_int_equal(drm_cholesky_solve(2, L, 1, B), DRM_ERR_NOT_SPD);
  L[3] = 1.0;
  L[1] = NAN;
  assert_int_equal(drm_cholesky_solve(2, L, 1, B), DRM_ERR_NONFINITE);
  L[1] = 1.0;
  L[2] = NAN; /* the upper triangle is never read */
  assert_int_equal(drm_cholesky_solve(2, L, 1, B), DRM_OK);
  assert_true(fabs(B[0] - (1.0 / 4.0 - (2.0 - 0.5) / 2.0)) < TOL && fabs(B[1] - 1.5) < TOL);
  assert_int_equal(drm_cholesky_solve(1, tiny, 1, big), DRM_ERR_OVERFLOW);
  assert_int_equal(drm_cholesky_solve(2, L, 0, B), DRM_ERR_DIM);
  assert_int_equal(drm_cholesky_solve(2, NULL, 1, B), DRM_ERR_NULL);
}

/* the finiteness check behind every DRM_OK: one Inf or NaN anywhere in a vector of any length
 * (the 16-wide sums, their tail, both) is caught; all-finite vectors whose sums overflow
 * (DBL_MAX everywhere) are still finite */
static void test_all_finite_every_position(void **state) {
  double x[70] = {0.0}, bad[3] = {NAN, INFINITY, -INFINITY};
  size_t n, p;
  int b;
  (void)state;
  for (n = 0; n <= 70; ++n) {
    for (p = 0; p < n; ++p) x[p] = (double)p - 3.5;
    assert_true(drm__all_finite(n, x));
    for (p = 0; p < n; ++p) x[p] = p % 2 ? DBL_MAX : -DBL_MAX;
    assert_true(drm__all_finite(n, x));
    for (p = 0; p < n; ++p) x[p] = DBL_MAX;
    assert_true(drm__all_finite(n, x));
    for (p = 0; p < n; ++p)
      for (b = 0; b < 3; ++b) {
        size_t r;
        for (r = 0; r < n; ++r) x[r] = r % 3 ? DBL_MAX : 1.0;
        x[p] = bad[b];
        assert_false(drm__all_finite(n, x));
      }
  }
  /* +Inf and -Inf in two sums, which meet as NaN, and both signs in one */
  for (p = 0; p < 40; ++p) x[p] = 0.5;
  x[3] = INFINITY, x[19] = -INFINITY;
  assert_false(drm__all_finite(40, x));
}

/* the SVD of a large zero matrix completes U and V in O(n^3) (fuzz_measures: a 294 x 294 B timed
 * out, the completion restarting from e_0 for every column made it O(n^4): 1024 x 1024 took
 * minutes) */
static void test_svd_of_a_large_zero_matrix(void **state) {
  const int n = 256;
  size_t nw = drm_svd_work_size(n, n);
  double *A = calloc((size_t)n * n, sizeof(double)), *U = malloc(sizeof(double) * (size_t)n * n);
  double *V = malloc(sizeof(double) * (size_t)n * n), *s = malloc(sizeof(double) * n), *w = malloc(sizeof(double) * nw);
  clock_t t0 = clock();
  int i;
  (void)state;
  assert_true(A != NULL && U != NULL && V != NULL && s != NULL && w != NULL);
  assert_int_equal(drm_svd(n, n, A, U, s, V, w, nw), DRM_OK);
  /* 0.003 s natively, where the quartic completion took 2.5 s (valgrind is 50 times slower:
   * skip the bound there; its preload library names it in LD_PRELOAD) */
  if (getenv("LD_PRELOAD") == NULL || strstr(getenv("LD_PRELOAD"), "vgpreload") == NULL)
    assert_true((double)(clock() - t0) / CLOCKS_PER_SEC < 1.0);
  for (i = 0; i < n; ++i) assert_true(s[i] == 0.0);
  assert_orthonormal_columns(n, n, U);
  assert_orthonormal_columns(n, n, V);
  free(A), free(U), free(V), free(s), free(w);
}

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_status_messages),
      cmocka_unit_test(test_all_finite_every_position),
      cmocka_unit_test(test_cholesky),
      cmocka_unit_test(test_svd_shapes_and_rank_deficiency),
      cmocka_unit_test(test_pinv_moore_penrose),
      cmocka_unit_test(test_cholesky_solve_refuses_bad_factors),
      cmocka_unit_test(test_svd_of_a_large_zero_matrix),
  };
  return cmocka_run_group_tests(tests, NULL, NULL);
}
