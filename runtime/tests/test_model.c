/* test_model.c: cmocka tests of runtime/model.c: the kernels of the generated arm tables through
 * drm_kernel_eval and drm_kernel_eval_batch against closed forms and against each other, the
 * workspace's size and carving, and the statuses of bad tables, inputs and outputs (the
 * fuzzers' findings are regressions here). */
#include "test_common.h"
#include "drm_model.h"
#include "linalg.h"
#include "manipulator_model.h"
#include "manipulator_paper_model.h"

static void test_kernels_against_closed_form(void **state) {
  const drm_model *m = drm_model_manipulator_get();
  drm_data wk;
  double *buf = work_for(m, &wk);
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
  assert_int_equal(drm_data_init(&wk, m, buf, 1), DRM_ERR_WORKSPACE);
  free(buf);
}

/* M symmetric and positive definite, and h(q, 0) = 0 (the Python oracles check the rest) */
static void test_dynamics_basic_properties(void **state) {
  const drm_model *m = drm_model_manipulator_paper_get();
  drm_data wk;
  double *buf = work_for(m, &wk);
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

/* a table whose kernel claims absurd work sizes (fuzz_model: the work size wrapped around to 48
 * bytes, and the evaluation would have written past them) */
static int absurd_work(drm_int *a, drm_int *r, drm_int *iw, drm_int *w) {
  *a = (drm_int)1 << 61, *r = 1, *iw = 0, *w = (drm_int)1 << 62;
  return 0;
}

static void test_work_size_refuses_absurd_tables(void **state) {
  const drm_model *m = drm_model_manipulator_get();
  drm_kernel kernels[64];
  drm_model copy = *m;
  drm_data wk;
  double buf[64];
  (void)state;
  assert_true(m->nkernels <= 64);
  memcpy(kernels, m->kernels, sizeof(drm_kernel) * (size_t)m->nkernels);
  kernels[2].work = absurd_work;
  copy.kernels = kernels;
  assert_int_equal(drm_data_work_size(&copy), 0);
  assert_int_equal(drm_data_init(&wk, &copy, buf, 64), DRM_ERR_KERNEL);
  kernels[2].work = m->kernels[2].work;
  kernels[2].eval = NULL;
  assert_int_equal(drm_data_work_size(&copy), 0);
  copy.kernels = m->kernels;
  copy.nv = DRM_MAX_DIM + 1;
  assert_int_equal(drm_data_work_size(&copy), 0);
  assert_int_equal(drm_data_init(&wk, &copy, buf, 64), DRM_ERR_DIM);
  copy.nv = m->nv;
  copy.point_names = NULL;
  assert_int_equal(drm_find_point(&copy, "tip1"), DRM_ERR_DIM);
  assert_int_equal(drm_find_point(m, NULL), DRM_ERR_NULL);
}

/* the work may start at any double's address; exactly drm_data_work_size doubles are enough */
static void test_work_init_any_alignment(void **state) {
  const drm_model *m = drm_model_manipulator_get();
  size_t nb = drm_data_work_size(m);
  double *block = malloc((nb + 4) * sizeof(double));
  double q[4] = {0.1, 0.2, 0.3, 0.4}, M[16], ref[16];
  const double *in[1];
  double *out[1];
  drm_data wk;
  int off, k = drm_find_kernel(m, DRM_KERNEL_MASS_MATRIX, -1);
  (void)state;
  assert_non_null(block);
  in[0] = q;
  for (off = 0; off < 4; ++off) {
    assert_int_equal(drm_data_init(&wk, m, block + off, nb), DRM_OK);
    assert_int_equal(drm_data_init(&wk, m, block + off, nb - 1), DRM_ERR_WORKSPACE);
    assert_int_equal(drm_data_init(&wk, m, block + off, nb), DRM_OK);
    out[0] = off == 0 ? ref : M;
    assert_int_equal(drm_kernel_eval(m, &wk, k, in, out), DRM_OK);
    if (off > 0) assert_memory_equal(M, ref, sizeof M);
  }
  /* a drm_data claiming less than a kernel needs */
  wk.sz_arg = 0;
  assert_int_equal(drm_kernel_eval(m, &wk, k, in, out), DRM_ERR_WORKSPACE);
  free(block);
}

/* a kernel that writes one non-finite entry into a real kernel's outputs, where the test says */
static drm_eval_fn poison_eval_real;
static int poison_out = -1; /* which output, -1: none */
static size_t poison_at;
static double poison_value;
static int poison_eval(const double **arg, double **res, drm_int *iw, double *w, int mem) {
  int st = poison_eval_real(arg, res, iw, w, mem);
  if (st == 0 && poison_out >= 0) res[poison_out][poison_at] = poison_value;
  return st;
}

/* DRM_OK promises finite outputs: an Inf or NaN at the first, a middle or the last entry of any
 * output of the combined kernel (M, h, g, every J) is DRM_ERR_OVERFLOW, for the single and the
 * batched call */
static void test_kernel_eval_catches_nonfinite_outputs(void **state) {
  const drm_model *m0 = drm_model_manipulator_get();
  drm_model m = *m0;
  drm_kernel kernels[64];
  drm_data wk;
  double *buf;
  double q[4] = {0.3, -0.7, 1.1, 0.4}, qd[4] = {0.2, 0.1, -0.3, 0.5}, bad[3] = {NAN, INFINITY, -INFINITY};
  double M[16], h[4], g[4], J[6 * 4 * 4];
  double *out[4];
  const double *in[2];
  int k, o, b, p, failed;
  (void)state;
  assert_true(m0->nkernels <= 64);
  memcpy(kernels, m0->kernels, sizeof(drm_kernel) * (size_t)m0->nkernels);
  m.kernels = kernels;
  k = drm_find_kernel(&m, DRM_KERNEL_DYNAMICS, -1);
  assert_true(k >= 0);
  poison_eval_real = kernels[k].eval;
  kernels[k].eval = poison_eval;
  buf = work_for(&m, &wk);
  in[0] = q, in[1] = qd;
  out[0] = M, out[1] = h, out[2] = g, out[3] = J;
  poison_out = -1;
  assert_int_equal(drm_kernel_eval(&m, &wk, k, in, out), DRM_OK);
  for (o = 0; o < 4; ++o) {
    size_t len = drm_kernel_out_count(&m, k, o), at[3];
    assert_true(len > 2);
    at[0] = 0, at[1] = len / 2, at[2] = len - 1;
    for (p = 0; p < 3; ++p)
      for (b = 0; b < 3; ++b) {
        poison_out = o, poison_at = at[p], poison_value = bad[b];
        assert_int_equal(drm_kernel_eval(&m, &wk, k, in, out), DRM_ERR_OVERFLOW);
        assert_int_equal(drm_kernel_eval_batch(&m, &wk, k, 1, in, out, &failed), DRM_ERR_OVERFLOW);
        assert_int_equal(failed, 0);
      }
  }
  poison_out = -1;
  free(buf);
}

/* a batch of kernel calls is, block by block, the single calls' bits; a NaN stops it where it is */
static void test_kernel_batch_equals_single_calls(void **state) {
  const drm_model *m = drm_model_manipulator_get();
  enum { COUNT = 5 };
  int kinds[3] = {DRM_KERNEL_MASS_MATRIX, DRM_KERNEL_DYNAMICS, DRM_KERNEL_JACOBIAN_DOT_QDOT};
  int points[3] = {-1, -1, 1}, t, i, c, failed;
  size_t nb = drm_data_work_size(m);
  double *buf = malloc(nb * sizeof(double));
  drm_data wk;
  uint64_t seed = 7;
  double Q[COUNT * 4], QD[COUNT * 4];
  (void)state;
  assert_non_null(buf);
  assert_int_equal(drm_data_init(&wk, m, buf, nb), DRM_OK);
  fill_random(&seed, COUNT * 4, Q);
  fill_random(&seed, COUNT * 4, QD);
  for (t = 0; t < 3; ++t) {
    int k = drm_find_kernel(m, kinds[t], points[t]), nout;
    double *batch[8], *one[8], *b0;
    const double *in[2];
    size_t sz[8];
    assert_true(k >= 0);
    nout = m->kernels[k].n_out;
    for (i = 0; i < nout; ++i) {
      sz[i] = drm_kernel_out_count(m, k, i);
      assert_true(sz[i] > 0);
      batch[i] = calloc(COUNT * sz[i], sizeof(double));
      one[i] = calloc(sz[i], sizeof(double));
    }
    assert_int_equal(drm_kernel_out_count(m, k, nout), 0);
    in[0] = Q;
    in[1] = QD;
    assert_int_equal(drm_kernel_eval_batch(m, &wk, k, COUNT, in, batch, &failed), DRM_OK);
    assert_int_equal(failed, -1);
    for (c = 0; c < COUNT; ++c) {
      const double *in1[2];
      in1[0] = Q + 4 * c;
      in1[1] = QD + 4 * c;
      assert_int_equal(drm_kernel_eval(m, &wk, k, in1, one), DRM_OK);
      for (i = 0; i < nout; ++i) assert_memory_equal(one[i], batch[i] + c * sz[i], sz[i] * sizeof(double));
    }
    /* count 0 writes nothing; a negative count is refused */
    assert_int_equal(drm_kernel_eval_batch(m, &wk, k, 0, in, batch, &failed), DRM_OK);
    assert_int_equal(drm_kernel_eval_batch(m, &wk, k, -1, in, batch, &failed), DRM_ERR_DIM);
    /* an output over an input, or over another output */
    b0 = batch[0];
    batch[0] = Q;
    assert_int_equal(drm_kernel_eval_batch(m, &wk, k, COUNT, in, batch, &failed), DRM_ERR_OVERLAP);
    batch[0] = one[0];
    if (nout > 1) {
      double *keep = batch[1];
      batch[1] = batch[0] + 1;
      assert_int_equal(drm_kernel_eval_batch(m, &wk, k, 1, in, batch, &failed), DRM_ERR_OVERLAP);
      batch[1] = keep;
    }
    free(b0);
    for (i = 0; i < nout; ++i) {
      if (i > 0) free(batch[i]);
      free(one[i]);
    }
  }
  /* a NaN at configuration 3 stops the loop there */
  {
    int k = drm_find_kernel(m, DRM_KERNEL_MASS_MATRIX, -1);
    double *out[1];
    const double *in[1];
    out[0] = calloc(COUNT * 16, sizeof(double));
    Q[3 * 4 + 2] = NAN;
    in[0] = Q;
    assert_int_equal(drm_kernel_eval_batch(m, &wk, k, COUNT, in, out, &failed), DRM_ERR_NONFINITE);
    assert_int_equal(failed, 3);
    assert_int_equal(drm_kernel_eval_batch(m, &wk, k, COUNT, in, NULL, &failed), DRM_ERR_NULL);
    assert_int_equal(failed, -1);
    free(out[0]);
  }
  free(buf);
}

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_kernel_eval_catches_nonfinite_outputs),
      cmocka_unit_test(test_kernel_batch_equals_single_calls),
      cmocka_unit_test(test_kernels_against_closed_form),
      cmocka_unit_test(test_dynamics_basic_properties),
      cmocka_unit_test(test_work_size_refuses_absurd_tables),
      cmocka_unit_test(test_work_init_any_alignment),
  };
  return cmocka_run_group_tests(tests, NULL, NULL);
}
