/* test_map_fixed.c: cmocka tests of runtime/map_fixed.c: the fixed-size path of the map (one
 * configuration, and two packed together) and its loop, each against the general path of
 * measures.c, byte for byte. */
#include "test_common.h"
#include "internal.h"
#include "manipulator_model.h"
#include "manipulator_paper_model.h"
#include "map.h"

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

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_map_fixed_path_equals_general),
      cmocka_unit_test(test_map_fixed_loop_equals_general),
  };
  return cmocka_run_group_tests(tests, NULL, NULL);
}
