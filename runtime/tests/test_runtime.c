/* test_runtime.c: cmocka unit tests of the C runtime, with no Python anywhere.
 * Oracles: algebraic identities (reconstruction, orthonormality, Moore-Penrose), closed forms
 * of the planar arm, and the status of every bad input. */
#include <float.h>
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include <cmocka.h>

#include "drm.h"
#include "internal.h"
#include "manipulator_model.h"
#include "manipulator_paper_model.h"
#if defined(__has_include)
#if __has_include("walker.h") && __has_include("humanoid_r_ext_walker.h")
#include "humanoid_r_ext_walker.h"
#include "walker.h"
#define HAVE_WALKER 1
#endif
#endif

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

/* one workspace for a model, freed by the caller */
static double *work_for(const drm_model *m, drm_data *wk) {
  size_t nb = drm_data_work_size(m);
  double *buf = malloc(nb * sizeof(double));
  assert_non_null(buf);
  assert_int_equal(drm_data_init(wk, m, buf, nb), DRM_OK);
  return buf;
}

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

/* drm__map_point's fixed-size path (map_fixed.c) against its general path on the same matrices:
 * the same status and the same doubles bit for bit (the outputs compared as bytes, sentinels
 * included, so a value one path writes and the other does not also fails). The arm's kernels at
 * random and at singular and near-singular postures, then made-up matrices: every scale from
 * 2^-700 to 2^700, hand tasks of rank 1 within 1e-17 .. 1e-6, measured rows in the hand's span,
 * zero and tiny columns, ill-conditioned, non-SPD and tiny-pivot mass matrices, three rtols. */
struct map_point_out {
  double rmm, drmm, sv_rme[2], sv_drm[2];
  int rank_rme, rank_drm, st;
};

/* the previous problem at each of the tests' rtols, paired with the next (drm__map_pair_fixed):
 * each half of a pair must give what the general path gave for it alone, whichever path the pair
 * takes and whatever its partner is */
static struct {
  double M[16], JjT[8], JnT[8];
  struct map_point_out o;
  int have;
} map_prev[3];
static int map_npacked, map_npairs;

static void map_pair_check(int t, const double *M, const double *JjT, const double *JnT, double rtol,
                           const struct map_point_out *general) {
  int order, l;
  if (map_prev[t].have)
    for (order = 0; order < 2; ++order) {
      const double *Ms[2], *Js[2], *Ns[2];
      const struct map_point_out *want[2];
      struct map_point_out got[2];
      double rmm[2], drmm[2], svr[4], svd[4];
      int rr[2], rd[2], st[2];
      for (l = 0; l < 2; ++l) {
        int prev = (l == 0) == (order == 0);
        Ms[l] = prev ? map_prev[t].M : M, Js[l] = prev ? map_prev[t].JjT : JjT, Ns[l] = prev ? map_prev[t].JnT : JnT;
        want[l] = prev ? &map_prev[t].o : general;
        rmm[l] = drmm[l] = svr[2 * l] = svr[2 * l + 1] = svd[2 * l] = svd[2 * l + 1] = -7.0;
        rr[l] = rd[l] = -7;
      }
      map_npacked += drm__map_pair_fixed(Ms, Js, Ns, rtol, rmm, rr, svr, drmm, rd, svd, st);
      ++map_npairs;
      for (l = 0; l < 2; ++l) {
        memset(&got[l], 0, sizeof got[l]);
        got[l].rmm = rmm[l], got[l].drmm = drmm[l], got[l].sv_rme[0] = svr[2 * l], got[l].sv_rme[1] = svr[2 * l + 1];
        got[l].sv_drm[0] = svd[2 * l], got[l].sv_drm[1] = svd[2 * l + 1];
        got[l].rank_rme = rr[l], got[l].rank_drm = rd[l], got[l].st = st[l];
        if (memcmp(&got[l], want[l], sizeof got[l]) != 0)
          fail_msg("pair half %d: st %d rmm %.17g drmm %.17g sv %.17g %.17g; general: st %d rmm %.17g drmm %.17g sv "
                   "%.17g %.17g (rtol %g)",
                   l, got[l].st, got[l].rmm, got[l].drmm, got[l].sv_drm[0], got[l].sv_drm[1], want[l]->st,
                   want[l]->rmm, want[l]->drmm, want[l]->sv_drm[0], want[l]->sv_drm[1], rtol);
      }
    }
  memcpy(map_prev[t].M, M, sizeof map_prev[t].M);
  memcpy(map_prev[t].JjT, JjT, sizeof map_prev[t].JjT);
  memcpy(map_prev[t].JnT, JnT, sizeof map_prev[t].JnT);
  map_prev[t].o = *general;
  map_prev[t].have = 1;
}

static void map_point_both(const double *M, const double *JjT, const double *JnT, double rtol, int t, int *nok) {
  struct map_point_out o[2];
  double w[64];
  int g;
  assert_true(drm__map_point_work_size(4, 2, 2) <= 64);
  for (g = 0; g < 2; ++g) {
    memset(&o[g], 0, sizeof o[g]);
    o[g].rmm = o[g].drmm = o[g].sv_rme[0] = o[g].sv_rme[1] = o[g].sv_drm[0] = o[g].sv_drm[1] = -7.0;
    o[g].rank_rme = o[g].rank_drm = -7;
    o[g].st = drm__map_point(4, 2, 2, M, JjT, JnT, rtol, g, &o[g].rmm, &o[g].rank_rme, o[g].sv_rme, &o[g].drmm,
                             &o[g].rank_drm, o[g].sv_drm, w);
  }
  if (memcmp(&o[0], &o[1], sizeof o[0]) != 0)
    fail_msg("fixed path: st %d rmm %.17g drmm %.17g sv %.17g %.17g; general: st %d rmm %.17g drmm %.17g sv %.17g "
             "%.17g (rtol %g)",
             o[0].st, o[0].rmm, o[0].drmm, o[0].sv_drm[0], o[0].sv_drm[1], o[1].st, o[1].rmm, o[1].drmm,
             o[1].sv_drm[0], o[1].sv_drm[1], rtol);
  if (o[0].st == DRM_OK) ++*nok;
  map_pair_check(t, M, JjT, JnT, rtol, &o[1]);
}

static void test_map_fixed_path_equals_general(void **state) {
  const drm_model *m = drm_model_manipulator_get();
  const double rtols[3] = {1e-9, 0.0, 0.5};
  const double sing[8] = {0.0, 1e-300, -1e-200, 1e-17, 1e-12, -1e-8, 1e-4, PI};
  drm_data wk;
  double *buf = work_for(m, &wk);
  uint64_t seed = 20261216;
  double M[16], J[96], JjT[8], JnT[8], A[16], q[4];
  const double *in[1];
  double *out[2];
  int k = drm_find_kernel(m, DRM_KERNEL_MASS_JACOBIANS, -1), c, i, j, t, nok = 0, ncase = 0;
  (void)state;
  assert_true(k >= 0);
  in[0] = q;
  out[0] = M;
  out[1] = J;
  /* the arm: random postures, then the paper's family with q2 and q4 at and near 0 and pi */
  for (c = 0; c < 4000 + 64; ++c) {
    if (c < 4000) {
      fill_random(&seed, 4, q);
      for (i = 0; i < 4; ++i) q[i] *= PI;
    } else {
      double q2 = sing[(c - 4000) % 8], q4 = sing[(c - 4000) / 8];
      q[0] = -q2 / 2.0, q[1] = q2, q[2] = -(q2 + q4) / 2.0, q[3] = q4;
    }
    assert_int_equal(drm_kernel_eval(m, &wk, k, in, out), DRM_OK);
    for (j = 0; j < 4; ++j)
      for (i = 0; i < 2; ++i) JjT[j + 4 * i] = J[24 * j + 6 + i], JnT[j + 4 * i] = J[24 * j + 18 + i];
    for (t = 0; t < 3; ++t, ++ncase) map_point_both(M, JjT, JnT, rtols[t], t, &nok);
  }
  /* made-up matrices */
  for (c = 0; c < 20000; ++c) {
    int kind = c % 10;
    double sj = ldexp(1.0, (int)(lcg_state_next(&seed) * 700.0)), sm = ldexp(1.0, (int)(lcg_state_next(&seed) * 600.0));
    double eps = pow(10.0, -6.0 - 11.0 * fabs(lcg_state_next(&seed)));
    fill_random(&seed, 16, A);
    fill_random(&seed, 8, JjT);
    fill_random(&seed, 8, JnT);
    /* M = A A^T + a little of the identity */
    for (j = 0; j < 4; ++j)
      for (i = 0; i < 4; ++i) {
        double v = i == j ? 1e-3 : 0.0;
        int p;
        for (p = 0; p < 4; ++p) v += A[i + 4 * p] * A[j + 4 * p];
        M[i + 4 * j] = v;
      }
    if (kind == 1) /* the hand task of rank 1 within eps */
      for (i = 0; i < 4; ++i) JnT[4 + i] = 0.7 * JnT[i] + eps * JnT[4 + i];
    if (kind == 2) /* a measured row in the hand's span, the other nearly */
      for (i = 0; i < 4; ++i) JjT[i] = 2.0 * JnT[i] - JnT[4 + i], JjT[4 + i] = JnT[i] + eps * JjT[4 + i];
    if (kind == 3) /* a zero and a tiny column */
      for (i = 0; i < 4; ++i) JnT[i] = 0.0, JjT[4 + i] *= 1e-300;
    if (kind == 4) /* both hand rows zero */
      for (i = 0; i < 8; ++i) JnT[i] = 0.0;
    if (kind == 5) /* M ill-conditioned: a near-null direction */
      for (j = 0; j < 4; ++j)
        for (i = 0; i < 4; ++i) M[i + 4 * j] = A[i] * A[j] + (i == j ? eps : 0.0);
    if (kind == 6) /* M not SPD */
      M[5] = -fabs(M[5]);
    if (kind == 7) /* measured rows equal to the hand's */
      for (i = 0; i < 8; ++i) JjT[i] = JnT[i];
    if (kind == 8) { /* pivots below 2^-500: the solve's division path */
      sm = 0x1p-1010;
      if (c % 20 == 8) sm = 0x1p1010;
    }
    for (i = 0; i < 16; ++i) M[i] *= sm;
    for (i = 0; i < 8; ++i) JjT[i] *= sj, JnT[i] *= (kind == 9 ? 1.0 / sj : sj);
    for (t = 0; t < 3; ++t, ++ncase) map_point_both(M, JjT, JnT, rtols[t], t, &nok);
  }
  /* most cases must get through to the measures; the pairs take both paths where there are two */
  assert_true(nok > ncase / 2);
  if (DRM__MAP_SSE2)
    assert_true(map_npacked > map_npairs / 10 && map_npacked < map_npairs);
  else
    assert_int_equal(map_npacked, 0);
  print_message("map pairs: %d of %d packed\n", map_npacked, map_npairs);
  free(buf);
}

/* the map's loop for the fixed shape (drm__map_fixed: two configurations at a time) against the
 * general loop on the same problem: the hand's z row asked for too (k = 3: the general path) is
 * exactly zero for the planar arm, and a zero column changes nothing in the general path's
 * arithmetic. Every output byte for byte, sentinels included; odd and even counts; a NaN
 * configuration and a NaN kernel output (the first or the second of a pair, the last one) stop
 * both loops at the same place with the same status and the same outputs before it. */
static drm_eval_fn flag_eval_real;
static double flag_q0; /* a configuration whose q0 is this gets a NaN output */
static int flag_out;
static size_t flag_at;
static int flag_eval(const double **arg, double **res, drm_int *iw, double *w, int mem) {
  int st = flag_eval_real(arg, res, iw, w, mem);
  if (st == 0 && arg[0][0] == flag_q0) res[flag_out][flag_at] = NAN;
  return st;
}

static void test_map_fixed_loop_equals_general(void **state) {
  const drm_model *m0 = drm_model_manipulator_paper_get();
  drm_model model = *m0, *m = &model;
  drm_kernel kernels[64];
  const double sing[8] = {0.0, 1e-300, -1e-200, 1e-17, 1e-12, -1e-8, 1e-4, PI};
  enum { COUNT = 2064 };
  drm_data wk;
  double *buf = work_for(m0, &wk);
  drm_map_spec spec;
  uint64_t seed = 17;
  double *Q = malloc(sizeof(double) * 4 * COUNT), *w, *o[2][4];
  int *ri[2][2], c, g, i, trial, failed[2], st[2];
  size_t nw;
  (void)state;
  /* the combined kernel, with a NaN output where the test says */
  assert_true(m0->nkernels <= 64);
  memcpy(kernels, m0->kernels, sizeof(drm_kernel) * (size_t)m0->nkernels);
  model.kernels = kernels;
  c = drm_find_kernel(m, DRM_KERNEL_MASS_JACOBIANS, -1);
  assert_true(c >= 0);
  flag_eval_real = kernels[c].eval;
  kernels[c].eval = flag_eval;
  memset(&spec, 0, sizeof spec);
  spec.point_j = 1, spec.point_n = 3, spec.m = 2, spec.rtol = 1e-9;
  spec.rows_j[1] = spec.rows_n[1] = 1, spec.rows_n[2] = 2;
  spec.k = 3;
  nw = drm_map_work_size(m, &spec);
  spec.k = 2;
  assert_true(drm_map_work_size(m, &spec) <= nw);
  w = malloc(sizeof(double) * nw);
  for (g = 0; g < 2; ++g) {
    for (i = 0; i < 4; ++i) o[g][i] = malloc(sizeof(double) * 2 * COUNT);
    ri[g][0] = malloc(sizeof(int) * COUNT), ri[g][1] = malloc(sizeof(int) * COUNT);
  }
  for (c = 0; c < COUNT; ++c) {
    double *q = Q + 4 * c;
    if (c < 2000) {
      fill_random(&seed, 4, q);
      for (i = 0; i < 4; ++i) q[i] *= PI;
    } else {
      double q2 = sing[(c - 2000) % 8], q4 = sing[(c - 2000) / 8];
      q[0] = -q2 / 2.0, q[1] = q2, q[2] = -(q2 + q4) / 2.0, q[3] = q4;
    }
  }
  for (trial = 0; trial < 8; ++trial) {
    int count = trial == 1 ? COUNT - 1 : trial == 2 ? 1 : COUNT;
    int bad = trial == 3 ? 1001 : trial == 4 ? 1000 : trial == 5 ? 333 : trial == 6 ? 334 : trial == 7 ? COUNT - 1 : 0;
    double keep = Q[4 * bad + 2], keep0 = Q[4 * bad];
    if (trial == 3 || trial == 4) Q[4 * bad + 2] = NAN;
    /* a NaN in the kernel's outputs at configuration bad: in a row of J the map does not read, in M */
    flag_q0 = NAN; /* equal to no q0 */
    if (trial >= 5) flag_q0 = Q[4 * bad] = 0.123456789;
    flag_out = trial == 6 ? 0 : 1, flag_at = trial == 6 ? 5 : 5 + 24 * 3;
    for (g = 0; g < 2; ++g) {
      spec.k = g ? 3 : 2;
      for (i = 0; i < 4; ++i) memset(o[g][i], 0x5a, sizeof(double) * 2 * COUNT);
      memset(ri[g][0], 0x5a, sizeof(int) * COUNT), memset(ri[g][1], 0x5a, sizeof(int) * COUNT);
      failed[g] = -7;
      st[g] = drm_reconfiguration_map(m, &wk, &spec, count, Q, o[g][0], o[g][1], ri[g][0], ri[g][1], o[g][2], o[g][3],
                                      &failed[g], w, nw);
    }
    assert_int_equal(st[0], st[1]);
    assert_int_equal(failed[0], failed[1]);
    assert_int_equal(st[0], trial < 3 ? DRM_OK : trial >= 5 ? DRM_ERR_OVERFLOW : DRM_ERR_NONFINITE);
    if (trial >= 3) assert_int_equal(failed[0], bad);
    for (i = 0; i < 4; ++i) assert_memory_equal(o[0][i], o[1][i], sizeof(double) * 2 * COUNT);
    assert_memory_equal(ri[0][0], ri[1][0], sizeof(int) * COUNT);
    assert_memory_equal(ri[0][1], ri[1][1], sizeof(int) * COUNT);
    Q[4 * bad + 2] = keep, Q[4 * bad] = keep0;
  }
  for (g = 0; g < 2; ++g) {
    for (i = 0; i < 4; ++i) free(o[g][i]);
    free(ri[g][0]), free(ri[g][1]);
  }
  free(Q), free(w), free(buf);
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

/* ---- bad inputs: every one gets a status (the fuzzers' findings are regressions here) -------- */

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

#ifdef HAVE_WALKER
/* a walker on the generated table, at bindings/walk.py's initial_posture() (right foot flat, a
 * crouch, the floating leg behind with its foot in the air) */
static drm_walker *walker_at_start(double **buf, const drm_walker_params *p) {
  const drm_walker_model *wm = &drm_walker_model_humanoid_r_ext;
  drm_walker_params d;
  drm_walker *w = NULL;
  double q[DRM_WALKER_MAX_NV] = {0}, qd[DRM_WALKER_MAX_NV] = {0};
  size_t nb = drm_walker_work_size(wm);
  assert_true(nb > 0);
  *buf = malloc(nb * sizeof(double));
  assert_non_null(*buf);
  if (!p) {
    drm_walker_default_params(wm, &d);
    p = &d;
  }
  assert_int_equal(drm_walker_init(*buf, nb, wm, p, &w), DRM_OK);
  /* tx ty tz ry q1..q18: q2 = -0.15, q3 = 0.3, q4 = 0.15, q5 = -0.3, q6 = 0.5 */
  q[5] = -0.15, q[6] = 0.3, q[7] = 0.15, q[8] = -0.3, q[9] = 0.5;
  assert_int_equal(drm_walker_reset(w, q, qd, 0), DRM_OK);
  return w;
}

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
 * trading roles, the world mirrored), and swapping twice is the identity */
static void test_walker_swap_map_moves_nothing(void **state) {
  const drm_walker_model *wm = &drm_walker_model_humanoid_r_ext;
  const drm_model *m = wm->model;
  double *buf, *wbuf;
  drm_walker *w = walker_at_start(&buf, NULL);
  drm_data wk;
  size_t nw = drm_data_work_size(m);
  int kP = drm_find_kernel(m, DRM_KERNEL_POINT_POSITIONS, -1), trial, i, k, nv = m->nv;
  uint64_t seed = 11;
  (void)state;
  wbuf = malloc(nw * sizeof(double));
  assert_non_null(wbuf);
  assert_int_equal(drm_data_init(&wk, m, wbuf, nw), DRM_OK);
  for (trial = 0; trial < 20; ++trial) {
    double q[DRM_WALKER_MAX_NV], qd[DRM_WALKER_MAX_NV], qn[DRM_WALKER_MAX_NV], qdn[DRM_WALKER_MAX_NV];
    double q2[DRM_WALKER_MAX_NV], qd2[DRM_WALKER_MAX_NV], Pa[3 * 32], Pb[3 * 32];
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

/* the contact law of one group: random problems, each answer checked against Coulomb's law */
static void test_walker_contact_law(void **state) {
  uint64_t seed = 5;
  int trial, found = 0;
  (void)state;
  for (trial = 0; trial < 3000; ++trial) {
    int k = 1 + trial % 3, n = 2 + k, i, j, r;
    double J[5 * 6], W[25], b[5], p[5], u[5], mu = 0.3 + 0.5 * (lcg_state_next(&seed) + 1.0), S = 0.0, pt, ut;
    double scale = 0.0;
    fill_random(&seed, (size_t)(n * 6), J);
    for (i = 0; i < n; ++i)
      for (j = 0; j < n; ++j) {
        double s = 0.0;
        for (r = 0; r < 6; ++r) s += J[i + r * n] * J[j + r * n];
        W[i + j * n] = s;
      }
    fill_random(&seed, (size_t)n, b);
    for (i = 0; i < n; ++i) scale = fmax(scale, fabs(b[i]));
    if (drm_walker_contact_law(k, W, b, mu, p) != DRM_OK) continue;
    ++found;
    for (i = 0; i < n; ++i) {
      double s = b[i];
      for (j = 0; j < n; ++j) s += W[i + j * n] * p[j];
      u[i] = s;
    }
    for (i = 2; i < n; ++i) {
      assert_true(p[i] >= 0.0);
      assert_true(u[i] >= -1e-9 * scale);
      assert_true(fabs(p[i] * u[i]) <= 1e-9 * scale * (1.0 + fabs(p[i])));
      S += p[i];
    }
    pt = sqrt(p[0] * p[0] + p[1] * p[1]);
    ut = sqrt(u[0] * u[0] + u[1] * u[1]);
    assert_true(pt <= mu * S * (1.0 + 1e-12) + 1e-300);
    if (pt < mu * S * (1.0 - 1e-9))
      assert_true(ut <= 1e-9 * scale); /* inside the cone: sticking */
    else if (ut > 1e-9 * scale)
      assert_true(p[0] * u[0] + p[1] * u[1] <= -(1.0 - 1e-9) * pt * ut); /* on its edge: against the slip */
  }
  assert_true(found > 2900); /* a Painleve-like case without a solution is rare */
  assert_int_equal(drm_walker_contact_law(0, NULL, NULL, 0.5, NULL), DRM_ERR_NULL);
}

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
#endif

/* ---- gradients (gradient.c) and the climb (climb.c) ------------------------------------------ */

static drm_map_spec arm_spec(const drm_model *m) {
  drm_map_spec sp;
  memset(&sp, 0, sizeof sp);
  sp.point_j = drm_find_point(m, "tip2");
  sp.point_n = drm_find_point(m, "tip4");
  sp.m = sp.k = 2;
  sp.rows_j[0] = sp.rows_n[0] = 0;
  sp.rows_j[1] = sp.rows_n[1] = 1;
  sp.rtol = 1e-9;
  return sp;
}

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

/* from the RMM peak (90, 90) deg, holding link 2's and link 4's tips on y = 0 (the sweep's posture
 * family), the climb of link 2's DRMM ends within 1 deg of the 1-deg grid's peak, (144, 149) for the
 * rod arm (test_map_finds_the_paper_peaks holds the grid to it) */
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

/* drm.h promises that no workspace query taking dimensions exceeds 4 (n + m + k)^2 doubles, so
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


/* ---- batches ------------------------------------------------------------------------------- */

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
      cmocka_unit_test(test_status_messages),
      cmocka_unit_test(test_all_finite_every_position),
      cmocka_unit_test(test_kernel_eval_catches_nonfinite_outputs),
      cmocka_unit_test(test_kernel_batch_equals_single_calls),
      cmocka_unit_test(test_measure_batches_equal_single_calls),
      cmocka_unit_test(test_cholesky),
      cmocka_unit_test(test_svd_shapes_and_rank_deficiency),
      cmocka_unit_test(test_pinv_moore_penrose),
      cmocka_unit_test(test_kernels_against_closed_form),
      cmocka_unit_test(test_dynamics_basic_properties),
      cmocka_unit_test(test_drm_null_space_property),
      cmocka_unit_test(test_map_finds_the_paper_peaks),
      cmocka_unit_test(test_map_fixed_path_equals_general),
      cmocka_unit_test(test_map_fixed_loop_equals_general),
      cmocka_unit_test(test_volumes_reach_drmsi),
      cmocka_unit_test(test_cholesky_solve_refuses_bad_factors),
      cmocka_unit_test(test_work_size_refuses_absurd_tables),
      cmocka_unit_test(test_work_init_any_alignment),
      cmocka_unit_test(test_overflow_is_a_status),
      cmocka_unit_test(test_measures_refuse_bad_arguments),
      cmocka_unit_test(test_dme_rme_offset_definitions),
      cmocka_unit_test(test_projection_with_tiny_rows),
      cmocka_unit_test(test_svd_of_a_large_zero_matrix),
      cmocka_unit_test(test_workspace_bound),
      cmocka_unit_test(test_adjoint_is_the_derivative),
      cmocka_unit_test(test_gradient_methods_agree),
      cmocka_unit_test(test_gradient_refuses_bad_arguments),
      cmocka_unit_test(test_climb_reaches_the_grid_peak),
#ifdef HAVE_WALKER
      cmocka_unit_test(test_walker_swap_map_refuses_nonfinite_rates),
      cmocka_unit_test(test_walker_swap_map_moves_nothing),
      cmocka_unit_test(test_walker_contact_law),
      cmocka_unit_test(test_walker_drop_and_rerun),
      cmocka_unit_test(test_walker_refuses_bad_arguments),
#endif
  };
  return cmocka_run_group_tests(tests, NULL, NULL);
}
