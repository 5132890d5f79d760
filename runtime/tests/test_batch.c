/* test_batch.c: cmocka tests of runtime/batch.c: each row-major batch of the linear algebra and
 * the measures is, problem by problem, the bits of the column-major call, and refuses what the
 * batches' conventions (status.h) refuse. */
#include "test_common.h"
#include "linalg.h"
#include "measures.h"

/* row-major (r x c) -> column-major, for the references below */
static void colmajor(int r, int c, const double *rowm, double *col) {
  int i, j;
  for (i = 0; i < r; ++i)
    for (j = 0; j < c; ++j) col[i + j * r] = rowm[i * c + j];
}

/* the measures' batches: each problem is the column-major function's bits, transposed */
static void test_measure_batches_equal_single_calls(void **state) {
  enum { N = 5, M = 3, K = 2, COUNT = 3 };
  double Mm[COUNT * N * N], Jj[COUNT * M * N], Jn[COUNT * K * N];
  double A[COUNT * M * N], s[COUNT * M], ax[COUNT * M * M], Mc[N * N], Jc[M * N], Nc[K * N], Ac[M * N];
  double s1[M], ax1[M * M], rowA[M * N], U[COUNT * M * M], V[COUNT * N * M], U1[M * M], V1[N * M];
  double *w, *w1;
  int rank[COUNT], rank1, c, failed, i, j;
  drm_ellipsoid e[COUNT], e1;
  size_t nw = drm_drme_batch_work_size(N, M, K), nw1 = drm_drme_work_size(N, M, K) + drm_ellipsoid_work_size(M, N);
  uint64_t seed = 11;
  (void)state;
  assert_true(nw > 0);
  w = malloc(nw * sizeof(double));
  w1 = malloc(nw1 * sizeof(double));
  fill_random(&seed, sizeof Jj / sizeof Jj[0], Jj);
  fill_random(&seed, sizeof Jn / sizeof Jn[0], Jn);
  for (c = 0; c < COUNT; ++c) {
    double R[N * N];
    fill_random(&seed, N * N, R);
    for (i = 0; i < N; ++i)
      for (j = 0; j < N; ++j) {
        int p;
        double v = i == j ? N : 0.0;
        for (p = 0; p < N; ++p) v += R[i + p * N] * R[j + p * N];
        Mm[c * N * N + i * N + j] = v;
      }
  }
  assert_int_equal(drm_drme_batch(N, M, K, COUNT, Mm, Jj, Jn, NULL, NULL, NULL, 1e-9, A, NULL, rank, s, ax, e,
                                 &failed, w, nw), DRM_OK);
  assert_int_equal(failed, -1);
  for (c = 0; c < COUNT; ++c) {
    colmajor(N, N, Mm + c * N * N, Mc);
    colmajor(M, N, Jj + c * M * N, Jc);
    colmajor(K, N, Jn + c * K * N, Nc);
    assert_int_equal(drm_drme_matrix(N, M, K, Mc, Jc, Nc, NULL, NULL, NULL, 1e-9, Ac, NULL, &rank1, w1, nw1), DRM_OK);
    assert_int_equal(drm_ellipsoid_analyze(M, N, Ac, 1e-9, s1, ax1, &e1, w1, nw1), DRM_OK);
    colmajor(N, M, Ac, rowA); /* column-major (M x N) read as row-major (N x M): its transpose */
    for (i = 0; i < M; ++i)
      for (j = 0; j < N; ++j) assert_memory_equal(&A[c * M * N + i * N + j], &Ac[i + j * M], sizeof(double));
    assert_memory_equal(s + c * M, s1, sizeof s1);
    for (i = 0; i < M; ++i)
      for (j = 0; j < M; ++j) assert_memory_equal(&ax[c * M * M + i * M + j], &ax1[i + j * M], sizeof(double));
    assert_int_equal(rank[c], rank1);
    assert_int_equal(e[c].rank, e1.rank);
    assert_memory_equal(&e[c].measure, &e1.measure, sizeof(double));
  }
  /* the SVD batch, the same way */
  nw = drm_svd_batch_work_size(M, N);
  assert_true(nw <= drm_drme_batch_work_size(N, M, K));
  assert_int_equal(drm_svd_batch(M, N, COUNT, Jj, U, s, V, &failed, w, nw), DRM_OK);
  for (c = 0; c < COUNT; ++c) {
    colmajor(M, N, Jj + c * M * N, Jc);
    assert_int_equal(drm_svd(M, N, Jc, U1, s1, V1, w1, drm_svd_work_size(M, N)), DRM_OK);
    assert_memory_equal(s + c * M, s1, sizeof s1);
    for (i = 0; i < N; ++i)
      for (j = 0; j < M; ++j) assert_memory_equal(&V[c * N * M + i * M + j], &V1[i + j * N], sizeof(double));
  }
  /* an asymmetric M, a NaN, an output over an input, a short workspace, count 0 and -1 */
  nw = drm_drme_batch_work_size(N, M, K);
  Mm[N * N + 1] += 1e-6;
  assert_int_equal(drm_dme_batch(N, M, COUNT, Mm, Jj, 1e-9, A, s, ax, e, &failed, w, drm_dme_batch_work_size(N, M)),
                   DRM_ERR_DOMAIN);
  assert_int_equal(failed, 1);
  Mm[N * N + 1] -= 1e-6;
  Jn[2 * K * N] = INFINITY;
  assert_int_equal(drm_drme_batch(N, M, K, COUNT, Mm, Jj, Jn, NULL, NULL, NULL, 1e-9, A, NULL, rank, s, ax, e,
                                 &failed, w, nw), DRM_ERR_NONFINITE);
  assert_int_equal(failed, 2);
  assert_int_equal(drm_drme_batch(N, M, K, COUNT, Mm, Jj, Jn, NULL, NULL, NULL, 1e-9, Jj + 1, NULL, rank, s, ax, e,
                                 &failed, w, nw), DRM_ERR_OVERLAP);
  assert_int_equal(drm_drme_batch(N, M, K, COUNT, Mm, Jj, Jn, NULL, NULL, NULL, 1e-9, A, NULL, rank, s, ax, e,
                                 &failed, w, nw - 1), DRM_ERR_WORKSPACE);
  assert_int_equal(drm_rme_batch(N, M, K, 0, Jj, Jn, 1e-9, A, rank, s, ax, e, &failed, w, nw), DRM_OK);
  assert_int_equal(drm_pinv_batch(M, N, -1, Jj, 1e-9, A, rank, &failed, w, nw), DRM_ERR_DIM);
  assert_int_equal(drm_nullspace_projector_batch(K, N, 1, Jn, 2.0, Mm, rank, &failed, w, nw), DRM_ERR_DOMAIN);
  assert_int_equal(drm_ellipsoid_batch(M, N, 1, Jj, 1e-9, s, ax, e, &failed, NULL, nw), DRM_ERR_NULL);
  free(w);
  free(w1);
}

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_measure_batches_equal_single_calls),
  };
  return cmocka_run_group_tests(tests, NULL, NULL);
}
