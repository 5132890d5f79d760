/* test_tree_model.c: cmocka tests of a tree-backed drm_model (drm_model.h: kernels with NULL eval
 * and work, evaluated by runtime/tree.c's loops) and of the loops' kinematic kinds (tree.h).
 *
 * Oracles: the arm's generated straight-line kernels (generated/manipulator, CasADi's trace of
 * codegen/dynamics.py), every kind but the contact and adjoint ones, against the same kinds of a
 * table pointing at the arm's tree table (runtime/tests/tree/, `python -m codegen.tree manipulator
 * --out runtime/tests/tree`), through drm_kernel_eval, the batch and drm_reconfiguration_map; a
 * coupling written out here against T' M T, J T and the tree at T q + c computed here; the
 * identity coupling against none, bit for bit; and the status of every broken entry and table. */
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
#include "manipulator_tree.h"
#include "tree.h"

#define TOL 1e-12
#define MAXK 32

/* max |a - b| / max(max |b|, 1): the Python tests' relative error */
static double rel_err(size_t count, const double *a, const double *b) {
  double d = 0.0, s = 1.0;
  size_t i;
  for (i = 0; i < count; ++i) {
    const double e = fabs(a[i] - b[i]);
    if (!(e <= d)) d = isnan(e) ? INFINITY : e; /* a NaN is no match */
    if (fabs(b[i]) > s) s = fabs(b[i]);
  }
  return d / s;
}

static double lcg(uint64_t *s) {
  *s = *s * 6364136223846793005ULL + 1442695040888963407ULL;
  return (double)(*s >> 11) / 9007199254740992.0 * 2.0 - 1.0;
}

/* the arm's table with every kernel the loops compute made a tree-backed entry (eval and work NULL),
 * on the loops' tables L */
typedef struct {
  drm_model m;
  drm_kernel k[MAXK];
  drm_model_loops loops;
} tree_model;

static void make_tree_model(tree_model *t, const drm_tree *tree, const drm_tree_points *pts,
                            const drm_tree_coupling *c) {
  const drm_model *g = &drm_model_manipulator;
  int i, n = 0, a, b;
  assert_true(g->nkernels <= MAXK);
  for (i = 0; i < g->nkernels; ++i) {
    if (drm_tree_kernel_arity(g->kernels[i].kind, &a, &b) != DRM_OK) continue;
    t->k[n] = g->kernels[i];
    t->k[n].eval = NULL;
    t->k[n].work = NULL;
    ++n;
  }
  t->m = *g;
  t->m.kernels = t->k;
  t->m.nkernels = n;
  t->loops.tree = tree;
  t->loops.points = pts;
  t->loops.coupling = c;
  t->m.loops = &t->loops;
}

static double *data_for(const drm_model *m, drm_data *wk) {
  size_t n = drm_data_work_size(m);
  double *buf;
  assert_true(n > 0);
  buf = malloc(sizeof(double) * n);
  assert_non_null(buf);
  assert_int_equal(drm_data_init(wk, m, buf, n), DRM_OK);
  return buf;
}

/* the doubles of every output of kernel k at (q, qd), back to back, into out (room for 4096) */
static int eval_all(const drm_model *m, drm_data *wk, int k, const double *q, const double *qd, double *out,
                    size_t *total) {
  const double *in[2] = {q, qd};
  double *o[4];
  size_t off = 0;
  int i;
  for (i = 0; i < m->kernels[k].n_out; ++i) {
    o[i] = out + off;
    off += drm_kernel_out_count(m, k, i);
  }
  assert_true(off <= 4096);
  *total = off;
  return drm_kernel_eval(m, wk, k, in, o);
}

static void test_every_kind_equals_the_straight_line_kernels(void **state) {
  const drm_model *g = &drm_model_manipulator;
  tree_model t;
  drm_data wg, wt;
  double *bg, *bt, q[4], qd[4], a[4096], b[4096];
  uint64_t s = 7;
  int k, trial, seen = 0;
  (void)state;
  make_tree_model(&t, &drm_tree_manipulator, &drm_tree_points_manipulator, NULL);
  bg = data_for(g, &wg);
  bt = data_for(&t.m, &wt);
  /* every kind of the generated table but the contact and adjoint ones */
  for (k = 0; k < g->nkernels; ++k)
    if (g->kernels[k].kind != DRM_KERNEL_MASS_JACOBIANS_ADJ && g->kernels[k].kind != DRM_KERNEL_CONTACT_DYNAMICS)
      ++seen;
  assert_int_equal(t.m.nkernels, seen);
  for (trial = 0; trial < 6; ++trial) {
    for (k = 0; k < 4; ++k) q[k] = 3.0 * lcg(&s), qd[k] = 2.0 * lcg(&s);
    for (k = 0; k < t.m.nkernels; ++k) {
      const drm_kernel *kr = &t.m.kernels[k];
      const int kg = drm_find_kernel(g, kr->kind, kr->point);
      size_t na, nb;
      assert_true(kg >= 0);
      assert_int_equal(drm_find_kernel(&t.m, kr->kind, kr->point), k);
      assert_int_equal(eval_all(&t.m, &wt, k, q, qd, a, &na), DRM_OK);
      assert_int_equal(eval_all(g, &wg, kg, q, qd, b, &nb), DRM_OK);
      assert_int_equal(na, nb);
      if (rel_err(na, a, b) > TOL) fail_msg("%s: relative error %g", kr->name, rel_err(na, a, b));
    }
  }
  free(bg), free(bt);
}

static void test_batch_and_map_take_the_loops(void **state) {
  const drm_model *g = &drm_model_manipulator;
  tree_model t;
  drm_data wg, wt;
  drm_map_spec spec;
  double *bg, *bt, Q[4 * 5], drmm[2][5], rmm[2][5], one[16], all[16 * 5], *w;
  uint64_t s = 11;
  const double *in[1];
  double *out[1];
  int i, c, failed, k;
  size_t nw;
  (void)state;
  make_tree_model(&t, &drm_tree_manipulator, &drm_tree_points_manipulator, NULL);
  bg = data_for(g, &wg);
  bt = data_for(&t.m, &wt);
  for (i = 0; i < 20; ++i) Q[i] = 2.0 * lcg(&s);
  /* the batch: each configuration's block the doubles of its own call */
  k = drm_find_kernel(&t.m, DRM_KERNEL_MASS_MATRIX, -1);
  in[0] = Q, out[0] = all;
  assert_int_equal(drm_kernel_eval_batch(&t.m, &wt, k, 5, in, out, &failed), DRM_OK);
  assert_int_equal(failed, -1);
  for (c = 0; c < 5; ++c) {
    in[0] = Q + 4 * c, out[0] = one;
    assert_int_equal(drm_kernel_eval(&t.m, &wt, k, in, out), DRM_OK);
    assert_memory_equal(one, all + 16 * c, sizeof one);
  }
  /* a NaN at configuration 2 stops the batch there */
  Q[4 * 2 + 1] = NAN;
  in[0] = Q, out[0] = all;
  assert_int_equal(drm_kernel_eval_batch(&t.m, &wt, k, 5, in, out, &failed), DRM_ERR_NONFINITE);
  assert_int_equal(failed, 2);
  Q[4 * 2 + 1] = 0.25;
  /* the map's fixed-size path (nv 4, two rows each) calls the combined kernel itself */
  memset(&spec, 0, sizeof spec);
  spec.point_j = 1, spec.point_n = 3, spec.m = spec.k = 2;
  spec.rows_j[1] = spec.rows_n[1] = 1;
  spec.rtol = 1e-9;
  nw = drm_map_work_size(&t.m, &spec);
  assert_true(nw > 0);
  w = malloc(sizeof(double) * (nw > drm_map_work_size(g, &spec) ? nw : drm_map_work_size(g, &spec)));
  assert_int_equal(drm_reconfiguration_map(&t.m, &wt, &spec, 5, Q, drmm[0], rmm[0], NULL, NULL, NULL, NULL, &failed,
                                           w, nw),
                   DRM_OK);
  assert_int_equal(drm_reconfiguration_map(g, &wg, &spec, 5, Q, drmm[1], rmm[1], NULL, NULL, NULL, NULL, &failed, w,
                                           drm_map_work_size(g, &spec)),
                   DRM_OK);
  for (c = 0; c < 5; ++c) {
    assert_true(fabs(drmm[0][c] - drmm[1][c]) <= 1e-9 * fabs(drmm[1][c]));
    assert_true(fabs(rmm[0][c] - rmm[1][c]) <= 1e-9 * fabs(rmm[1][c]));
  }
  free(bg), free(bt), free(w);
}

/* the refusals: what a CasADi table's broken entry gets, a broken tree-backed one gets too */
static void test_broken_entries_and_tables(void **state) {
  tree_model t;
  drm_tree_points fewer = drm_tree_points_manipulator;
  drm_data wk;
  double buf[64];
  int k;
  (void)state;
#define REFUSED(expr)                                                                                                  \
  do {                                                                                                                 \
    make_tree_model(&t, &drm_tree_manipulator, &drm_tree_points_manipulator, NULL);                                   \
    k = drm_find_kernel(&t.m, DRM_KERNEL_BIAS, -1);                                                                    \
    expr;                                                                                                              \
    assert_int_equal(drm_data_work_size(&t.m), 0);                                                                     \
    assert_int_equal(drm_data_init(&wk, &t.m, buf, 64), DRM_ERR_KERNEL);                                               \
  } while (0)
  REFUSED(t.m.loops = NULL);                                  /* NULL eval and work, but no loops' tables */
  REFUSED(t.k[k].work = drm_model_manipulator.kernels[0].work); /* one of the two NULL */
  REFUSED(t.k[k].eval = drm_model_manipulator.kernels[0].eval);
  REFUSED(t.k[k].n_in = 1);                                   /* not the kind's own arguments */
  REFUSED(t.k[k].n_out = 2);
  REFUSED(t.k[k].kind = DRM_KERNEL_MASS_JACOBIANS_ADJ);       /* kinds the loops do not compute */
  REFUSED(t.k[k].kind = DRM_KERNEL_CONTACT_DYNAMICS);
  REFUSED(t.k[k].kind = 99);
  REFUSED((t.k[k].kind = DRM_KERNEL_JACOBIAN, t.k[k].n_in = 1, t.k[k].point = 4)); /* a point out of range */
  REFUSED((t.k[k].kind = DRM_KERNEL_JACOBIAN, t.k[k].n_in = 1, t.k[k].point = -1));
  REFUSED((fewer.npoints = 3, t.loops.points = &fewer));      /* tables of another model */
  REFUSED(t.loops.points = NULL);
  REFUSED(t.loops.tree = NULL);
  REFUSED(t.m.nv = 3);
#undef REFUSED
}

static void test_statuses_of_a_call(void **state) {
  tree_model t;
  drm_data wk, shortw;
  double *buf, q[4] = {0.1, 0.2, 0.3, 0.4}, qd[4] = {1e200, 1.0, 1.0, 1.0}, h[4], M[16];
  const double *in[2] = {q, qd};
  double *out[1] = {h};
  int k;
  (void)state;
  make_tree_model(&t, &drm_tree_manipulator, &drm_tree_points_manipulator, NULL);
  buf = data_for(&t.m, &wk);
  k = drm_find_kernel(&t.m, DRM_KERNEL_BIAS, -1);
  assert_true(k >= 0);
  assert_int_equal(drm_kernel_out_count(&t.m, k, 0), 4);
  assert_int_equal(drm_kernel_out_count(&t.m, k, 1), 0);
  /* overflow from finite input, non-finite input, a NULL pointer, a short workspace */
  assert_int_equal(drm_kernel_eval(&t.m, &wk, k, in, out), DRM_ERR_OVERFLOW);
  qd[0] = NAN;
  assert_int_equal(drm_kernel_eval(&t.m, &wk, k, in, out), DRM_ERR_NONFINITE);
  qd[0] = 1.0;
  assert_int_equal(drm_kernel_eval(&t.m, &wk, k, in, out), DRM_OK);
  out[0] = NULL;
  assert_int_equal(drm_kernel_eval(&t.m, &wk, k, in, out), DRM_ERR_NULL);
  out[0] = M;
  shortw = wk;
  shortw.sz_w = drm_tree_kernel_work_size(&drm_tree_manipulator, &drm_tree_points_manipulator, NULL) - 1;
  assert_int_equal(drm_kernel_eval(&t.m, &shortw, drm_find_kernel(&t.m, DRM_KERNEL_MASS_MATRIX, -1), in, out),
                   DRM_ERR_WORKSPACE);
  assert_int_equal(drm_kernel_eval(&t.m, &wk, t.m.nkernels, in, out), DRM_ERR_NOT_FOUND);
  free(buf);
}

/* the loops' arguments of each kind, as drm_model.h's table says */
static void test_kernel_arity(void **state) {
  static const int kinds[] = {DRM_KERNEL_MASS_MATRIX, DRM_KERNEL_BIAS, DRM_KERNEL_GRAVITY,
                              DRM_KERNEL_POINT_POSITIONS, DRM_KERNEL_LINK_POSES, DRM_KERNEL_COM,
                              DRM_KERNEL_COM_JACOBIAN, DRM_KERNEL_COM_JACOBIAN_DOT_QDOT, DRM_KERNEL_JACOBIAN,
                              DRM_KERNEL_JACOBIAN_DOT_QDOT, DRM_KERNEL_DYNAMICS, DRM_KERNEL_MASS_JACOBIANS,
                              DRM_KERNEL_JACOBIANS, DRM_KERNEL_MASS_BIAS_GRAVITY, DRM_KERNEL_MASS_JACOBIANS_DIR};
  static const int ins[] = {1, 2, 1, 1, 1, 1, 1, 2, 1, 2, 2, 1, 1, 2, 2};
  static const int outs[] = {1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 4, 2, 1, 3, 2};
  int i, a, b;
  (void)state;
  for (i = 0; i < (int)(sizeof kinds / sizeof kinds[0]); ++i) {
    assert_int_equal(drm_tree_kernel_arity(kinds[i], &a, &b), DRM_OK);
    assert_int_equal(a, ins[i]);
    assert_int_equal(b, outs[i]);
  }
  assert_int_equal(drm_tree_kernel_arity(DRM_KERNEL_CONTACT_DYNAMICS, &a, &b), DRM_ERR_NOT_FOUND);
  assert_int_equal(a + b, 0);
  assert_int_equal(drm_tree_kernel_arity(DRM_KERNEL_MASS_JACOBIANS_ADJ, &a, &b), DRM_ERR_NOT_FOUND);
  assert_int_equal(drm_tree_kernel_arity(-1, &a, &b), DRM_ERR_NOT_FOUND);
  assert_int_equal(drm_tree_kernel_arity(DRM_KERNEL_COM, NULL, &b), DRM_ERR_NULL);
}

/* a kinematics-only tree (no mass, no inertia): M the armature alone, h = g = 0, the Jacobians and
 * positions those of the tree with mass, and no centre of mass (DRM_ERR_DOMAIN) */
static void test_a_tree_without_mass(void **state) {
  drm_tree light = drm_tree_manipulator;
  double mass[4] = {0, 0, 0, 0}, inertia[24] = {0}, c[3];
  tree_model t, heavy;
  drm_data wk, wh;
  double *buf, *bh, q[4] = {0.3, -1.2, 2.0, 0.7}, qd[4] = {0.5, -1.0, 1.5, 2.0}, a[4096], b[4096];
  int k;
  size_t na, nb, i;
  (void)state;
  light.mass = mass;
  light.inertia = inertia;
  light.armature = 0.25;
  make_tree_model(&t, &light, &drm_tree_points_manipulator, NULL);
  make_tree_model(&heavy, &drm_tree_manipulator, &drm_tree_points_manipulator, NULL);
  buf = data_for(&t.m, &wk);
  bh = data_for(&heavy.m, &wh);
  for (k = 0; k < t.m.nkernels; ++k) {
    const int kind = t.m.kernels[k].kind;
    const int st = eval_all(&t.m, &wk, k, q, qd, a, &na);
    if (kind == DRM_KERNEL_COM || kind == DRM_KERNEL_COM_JACOBIAN || kind == DRM_KERNEL_COM_JACOBIAN_DOT_QDOT) {
      assert_int_equal(st, DRM_ERR_DOMAIN);
      continue;
    }
    assert_int_equal(st, DRM_OK);
    if (kind == DRM_KERNEL_MASS_MATRIX || kind == DRM_KERNEL_MASS_BIAS_GRAVITY || kind == DRM_KERNEL_DYNAMICS ||
        kind == DRM_KERNEL_MASS_JACOBIANS)
      for (i = 0; i < 16; ++i) assert_true(a[i] == (i % 5 == 0 ? 0.25 : 0.0));
    if (kind == DRM_KERNEL_BIAS || kind == DRM_KERNEL_GRAVITY)
      for (i = 0; i < 4; ++i) assert_true(a[i] == 0.0);
    if (kind == DRM_KERNEL_MASS_BIAS_GRAVITY || kind == DRM_KERNEL_DYNAMICS)
      for (i = 16; i < 24; ++i) assert_true(a[i] == 0.0);
    if (kind == DRM_KERNEL_MASS_JACOBIANS_DIR)
      for (i = 0; i < 16; ++i) assert_true(a[i] == 0.0);
    /* the kinematics know nothing of mass: the same bits as the tree with mass */
    if (kind == DRM_KERNEL_JACOBIAN || kind == DRM_KERNEL_JACOBIAN_DOT_QDOT || kind == DRM_KERNEL_JACOBIANS ||
        kind == DRM_KERNEL_POINT_POSITIONS || kind == DRM_KERNEL_LINK_POSES) {
      assert_int_equal(eval_all(&heavy.m, &wh, k, q, qd, b, &nb), DRM_OK);
      assert_memory_equal(a, b, sizeof(double) * na);
    }
  }
  assert_int_equal(drm_tree_com(&light, q, c, a, drm_tree_work_size(&light)), DRM_ERR_DOMAIN);
  /* masses that cancel have no centre either */
  mass[0] = 1.0, mass[1] = -1.0;
  assert_int_equal(drm_tree_com(&light, q, c, a, drm_tree_work_size(&light)), DRM_ERR_DOMAIN);
  mass[1] = 0.0;
  assert_int_equal(drm_tree_com(&light, q, c, a, drm_tree_work_size(&light)), DRM_OK);
  free(buf), free(bh);
}

/* turned link frames: each pose's rotation is the table's link rotation times its frame[] */
static void test_link_poses_turn_frames_back(void **state) {
  drm_tree turned = drm_tree_manipulator;
  double frame[36], plain[48], back[48], *w, q[4] = {0.4, -0.3, 1.1, -2.0};
  const double ang[4] = {0.3, -1.0, 2.5, 0.0};
  size_t nw = drm_tree_work_size(&turned);
  int i, r, c, e;
  (void)state;
  /* rotations about x by ang[i] */
  for (i = 0; i < 4; ++i) {
    double *F = frame + 9 * i;
    memset(F, 0, sizeof(double) * 9);
    F[0] = 1.0, F[4] = cos(ang[i]), F[5] = sin(ang[i]), F[7] = -sin(ang[i]), F[8] = cos(ang[i]);
  }
  w = malloc(sizeof(double) * nw);
  assert_int_equal(drm_tree_link_poses(&drm_tree_manipulator, q, plain, w, nw), DRM_OK);
  turned.frame = frame;
  assert_int_equal(drm_tree_link_poses(&turned, q, back, w, nw), DRM_OK);
  for (i = 0; i < 4; ++i) {
    const double *R = plain + 12 * i + 3, *F = frame + 9 * i, *Rb = back + 12 * i + 3;
    assert_memory_equal(plain + 12 * i, back + 12 * i, sizeof(double) * 3);
    for (c = 0; c < 3; ++c)
      for (r = 0; r < 3; ++r) {
        double x = 0.0;
        for (e = 0; e < 3; ++e) x += R[r + 3 * e] * F[e + 3 * c];
        assert_true(fabs(Rb[r + 3 * c] - x) <= 1e-15);
      }
  }
  assert_int_equal(drm_tree_link_poses(&turned, q, NULL, w, nw), DRM_ERR_NULL);
  assert_int_equal(drm_tree_link_poses(&turned, q, back, w, nw - 1), DRM_ERR_WORKSPACE);
  free(w);
}

/* the identity coupling gives the uncoupled kernels' bits; a coupling with joint 3 following joint
 * 1 gives T' M T + armature I, T' h, J T, Jc T and the tree's positions, poses and J' q' at T q + c */
static void test_coupled_models(void **state) {
  static const int src_id[4] = {0, 1, 2, 3}, joint_id[4] = {0, 1, 2, 3};
  static const double one[4] = {1, 1, 1, 1}, zero[4] = {0, 0, 0, 0};
  /* three coordinates: tree joints 0, 1, 2 are coordinates 0, 1, 2; joint 3 = -0.5 q1 + 0.2 */
  static const int src3[4] = {0, 1, 2, 1}, joint3[3] = {0, 1, 2};
  static const double mult3[4] = {1, 1, 1, -0.5}, off3[4] = {0, 0, 0, 0.2};
  drm_tree bare = drm_tree_manipulator;
  drm_tree_coupling cid = {4, src_id, one, zero, 0.0, joint_id};
  drm_tree_coupling c3 = {3, src3, mult3, off3, 0.125, joint3};
  tree_model plain, ident, three;
  drm_data wp, wi;
  double *bp, *bi, *w, q[4] = {0.3, -0.7, 1.9, 0.0}, qd[4] = {-1.0, 0.5, 2.0, 0.0}, a[4096], b[4096];
  double qt[4], qdt[4], T[12], Mt[16], M[9], x[24], h[3], ht[4], J[18], Jt[48];
  const double *in[2];
  double *out[4];
  int k;
  size_t na, nb, nw, i, j, l;
  (void)state;
  bare.armature = 0.0;
  cid.armature = drm_tree_manipulator.armature;
  make_tree_model(&plain, &drm_tree_manipulator, &drm_tree_points_manipulator, NULL);
  make_tree_model(&ident, &bare, &drm_tree_points_manipulator, &cid);
  bp = data_for(&plain.m, &wp);
  bi = data_for(&ident.m, &wi);
  for (k = 0; k < plain.m.nkernels; ++k) {
    assert_int_equal(eval_all(&plain.m, &wp, k, q, qd, a, &na), DRM_OK);
    assert_int_equal(eval_all(&ident.m, &wi, k, q, qd, b, &nb), DRM_OK);
    assert_int_equal(na, nb);
    for (i = 0; i < na; ++i)
      if (a[i] != b[i]) fail_msg("%s: the identity coupling differs at %zu", plain.m.kernels[k].name, i);
  }
  /* LINK_POSES needs the coordinates' joints */
  cid.joint = NULL;
  assert_int_equal(eval_all(&ident.m, &wi, drm_find_kernel(&ident.m, DRM_KERNEL_LINK_POSES, -1), q, qd, b, &nb),
                   DRM_ERR_NULL);
  cid.joint = joint_id;
  free(bp), free(bi);

  /* the real coupling through drm_tree_kernel, against the tree's kernels at T q + c, projected here */
  make_tree_model(&three, &bare, &drm_tree_points_manipulator, &c3);
  three.m.nv = 3;
  assert_int_equal(drm_data_work_size(&three.m) > 0, 1);
  nw = drm_tree_kernel_work_size(&bare, &drm_tree_points_manipulator, &c3);
  w = malloc(sizeof(double) * nw);
  memset(T, 0, sizeof T);
  for (j = 0; j < 4; ++j) {
    qt[j] = mult3[j] * q[src3[j]] + off3[j];
    qdt[j] = mult3[j] * qd[src3[j]];
    T[j + 4 * (size_t)src3[j]] = mult3[j];
  }
  in[0] = q, in[1] = qd;
  /* M = T' Mt T + armature I */
  assert_int_equal(drm_tree_mass_matrix(&bare, qt, Mt, w, nw), DRM_OK);
  out[0] = M;
  assert_int_equal(drm_tree_kernel(&bare, &drm_tree_points_manipulator, &c3, DRM_KERNEL_MASS_MATRIX, -1, in, out, w,
                                   nw),
                   DRM_OK);
  for (i = 0; i < 3; ++i)
    for (j = 0; j < 3; ++j) {
      double v = i == j ? c3.armature : 0.0;
      for (k = 0; k < 4; ++k)
        for (l = 0; l < 4; ++l) v += T[k + 4 * i] * Mt[k + 4 * l] * T[l + 4 * j];
      x[i + 3 * j] = v;
    }
  assert_true(rel_err(9, M, x) <= TOL);
  /* h = T' ht at (T q + c, T q') */
  assert_int_equal(drm_tree_bias(&bare, qt, qdt, ht, w, nw), DRM_OK);
  out[0] = h;
  assert_int_equal(drm_tree_kernel(&bare, &drm_tree_points_manipulator, &c3, DRM_KERNEL_BIAS, -1, in, out, w, nw),
                   DRM_OK);
  for (i = 0; i < 3; ++i) {
    x[i] = 0.0;
    for (k = 0; k < 4; ++k) x[i] += T[k + 4 * i] * ht[k];
  }
  assert_true(rel_err(3, h, x) <= TOL);
  /* J of point 3 and Jc: J_tree T */
  assert_int_equal(drm_tree_jacobian(&bare, &drm_tree_points_manipulator, 3, qt, Jt, w, nw), DRM_OK);
  out[0] = J;
  assert_int_equal(drm_tree_kernel(&bare, &drm_tree_points_manipulator, &c3, DRM_KERNEL_JACOBIAN, 3, in, out, w, nw),
                   DRM_OK);
  for (i = 0; i < 6; ++i)
    for (j = 0; j < 3; ++j) {
      double v = 0.0;
      for (k = 0; k < 4; ++k) v += Jt[i + 6 * (size_t)k] * T[k + 4 * j];
      x[i + 6 * j] = v;
    }
  assert_true(rel_err(18, J, x) <= TOL);
  assert_int_equal(drm_tree_com_jacobian(&bare, qt, Jt, w, nw), DRM_OK);
  assert_int_equal(drm_tree_kernel(&bare, &drm_tree_points_manipulator, &c3, DRM_KERNEL_COM_JACOBIAN, -1, in, out, w,
                                   nw),
                   DRM_OK);
  for (i = 0; i < 3; ++i)
    for (j = 0; j < 3; ++j) {
      double v = 0.0;
      for (k = 0; k < 4; ++k) v += Jt[i + 3 * (size_t)k] * T[k + 4 * j];
      x[i + 3 * j] = v;
    }
  assert_true(rel_err(9, J, x) <= TOL);
  /* the positions, the centre of mass's J' q' and the coordinates' link poses: the tree's, at T q + c */
  assert_int_equal(drm_tree_point_positions(&bare, &drm_tree_points_manipulator, qt, Jt, w, nw), DRM_OK);
  assert_int_equal(drm_tree_kernel(&bare, &drm_tree_points_manipulator, &c3, DRM_KERNEL_POINT_POSITIONS, -1, in, out,
                                   w, nw),
                   DRM_OK);
  assert_memory_equal(J, Jt, sizeof(double) * 12);
  assert_int_equal(drm_tree_com_jacobian_dot_qdot(&bare, qt, qdt, Jt, w, nw), DRM_OK);
  assert_int_equal(drm_tree_kernel(&bare, &drm_tree_points_manipulator, &c3, DRM_KERNEL_COM_JACOBIAN_DOT_QDOT, -1,
                                   in, out, w, nw),
                   DRM_OK);
  assert_memory_equal(J, Jt, sizeof(double) * 3);
  assert_int_equal(drm_tree_link_poses(&bare, qt, Jt, w, nw), DRM_OK);
  out[0] = a;
  assert_int_equal(drm_tree_kernel(&bare, &drm_tree_points_manipulator, &c3, DRM_KERNEL_LINK_POSES, -1, in, out, w,
                                   nw),
                   DRM_OK);
  assert_memory_equal(a, Jt, sizeof(double) * 36);
  /* a coordinate joint that does not follow its coordinate one to one: not a coupling */
  {
    static const int wrong[3] = {0, 3, 2};
    c3.joint = wrong;
    assert_int_equal(drm_tree_coupling_check(&bare, &c3), DRM_ERR_DIM);
    assert_int_equal(drm_data_work_size(&three.m), 0);
    c3.joint = joint3;
  }
  free(w);
}

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_every_kind_equals_the_straight_line_kernels),
      cmocka_unit_test(test_batch_and_map_take_the_loops),
      cmocka_unit_test(test_broken_entries_and_tables),
      cmocka_unit_test(test_statuses_of_a_call),
      cmocka_unit_test(test_kernel_arity),
      cmocka_unit_test(test_a_tree_without_mass),
      cmocka_unit_test(test_link_poses_turn_frames_back),
      cmocka_unit_test(test_coupled_models),
  };
  return cmocka_run_group_tests(tests, NULL, NULL);
}
