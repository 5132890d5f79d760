/* test_tree.c: cmocka tests of runtime/tree.c on a table written here: the planar two-link arm
 * (both joints about +z, gravity -y), whose M, h, g, tip Jacobian and J' q' have textbook closed
 * forms; the combined calls give their parts' doubles; bad tables, points and workspaces get
 * statuses. The generated models' looped kernels are checked against the straight-line ones in
 * Python (tests/codegen/test_tree.py); no committed model uses the loops, so this is the C's own test. */
#include "test_common.h"
#include "drm_model.h"
#include "tree.h"

/* the arm: link lengths, masses, centres of mass along each link, rotational inertias about the
 * centres [m, kg, m, kg m^2]; gravity along -y [m/s^2] */
#define L1 0.5
#define L2 0.4
#define M1 2.0
#define M2 1.5
#define C1 0.3
#define C2 0.15
#define I1 0.04
#define I2 0.03
#define G 9.81

static const int two_parent[2] = {-1, 0};
static const int two_kind[2] = {DRM_TREE_REVOLUTE_Z, DRM_TREE_REVOLUTE_Z};
static const int two_placed[2] = {0, 0};
static const double two_axis[6] = {0, 0, 1, 0, 0, 1};
static const double two_rot[18] = {1, 0, 0, 0, 1, 0, 0, 0, 1, 1, 0, 0, 0, 1, 0, 0, 0, 1};
static const double two_xyz[6] = {0, 0, 0, L1, 0, 0};
static const double two_mass[2] = {M1, M2};
static const double two_com[6] = {C1, 0, 0, C2, 0, 0};
/* xx yy zz xy xz yz: only zz moves a planar arm; the others are there to be ignored */
static const double two_inertia[12] = {0.001, I1, I1, 0, 0, 0, 0.001, I2, I2, 0, 0, 0};
static const int tip_link[1] = {1};
static const double tip_offset[3] = {L2, 0, 0};

static drm_tree two_link(void) {
  drm_tree t;
  memset(&t, 0, sizeof t);
  t.name = "two_link";
  t.nv = 2;
  t.parent = two_parent;
  t.kind = two_kind;
  t.placed = two_placed;
  t.axis = two_axis;
  t.rot = two_rot;
  t.xyz = two_xyz;
  t.mass = two_mass;
  t.com = two_com;
  t.inertia = two_inertia;
  t.armature = 0.0;
  t.gravity[1] = -G;
  return t;
}

static drm_tree_points tip_point(void) {
  drm_tree_points p;
  p.npoints = 1;
  p.link = tip_link;
  p.offset = tip_offset;
  return p;
}

/* |a - b| within 1e-12 of the larger of 1 and |b| */
static void assert_close(double a, double b) { assert_true(fabs(a - b) <= 1e-12 * fmax(1.0, fabs(b))); }

/* M, h and g of the two-link arm against their closed forms, at postures and rates around the
 * circle; M symmetric, h(q, 0) = 0 */
static void test_tree_two_link_closed_form(void **state) {
  drm_tree t = two_link();
  size_t nw = drm_tree_work_size(&t);
  double *w = malloc(nw * sizeof(double)), M[4], h[4], g[2], Mc[4], hc[2], gc[2], zero[2] = {0, 0};
  uint64_t seed = 3;
  int trial;
  (void)state;
  assert_non_null(w);
  assert_int_equal(drm_tree_check(&t), DRM_OK);
  for (trial = 0; trial < 50; ++trial) {
    double q[2], qd[2], c2, s2, c1, c12;
    fill_random(&seed, 2, q);
    fill_random(&seed, 2, qd);
    q[0] *= PI, q[1] *= PI, qd[0] *= 3.0, qd[1] *= 3.0;
    c1 = cos(q[0]), c2 = cos(q[1]), s2 = sin(q[1]), c12 = cos(q[0] + q[1]);
    assert_int_equal(drm_tree_mass_matrix(&t, q, M, w, nw), DRM_OK);
    assert_close(M[0], I1 + I2 + M1 * C1 * C1 + M2 * (L1 * L1 + C2 * C2 + 2.0 * L1 * C2 * c2));
    assert_close(M[1], I2 + M2 * (C2 * C2 + L1 * C2 * c2));
    assert_true(M[1] == M[2]);
    assert_close(M[3], I2 + M2 * C2 * C2);
    assert_int_equal(drm_tree_bias(&t, q, qd, h, w, nw), DRM_OK);
    assert_close(h[0], -M2 * L1 * C2 * s2 * (2.0 * qd[0] * qd[1] + qd[1] * qd[1]));
    assert_close(h[1], M2 * L1 * C2 * s2 * qd[0] * qd[0]);
    assert_int_equal(drm_tree_bias(&t, q, zero, h + 2, w, nw), DRM_OK);
    assert_close(h[2], 0.0);
    assert_close(h[3], 0.0);
    assert_int_equal(drm_tree_gravity(&t, q, g, w, nw), DRM_OK);
    assert_close(g[0], (M1 * C1 + M2 * L1) * G * c1 + M2 * C2 * G * c12);
    assert_close(g[1], M2 * C2 * G * c12);
    /* the three at once are the three alone, bit for bit */
    assert_int_equal(drm_tree_mass_bias_gravity(&t, q, qd, Mc, hc, gc, w, nw), DRM_OK);
    assert_memory_equal(Mc, M, sizeof Mc);
    assert_memory_equal(hc, h, sizeof hc);
    assert_memory_equal(gc, g, sizeof gc);
  }
  free(w);
}

/* the tip's Jacobian and J' q' against the arm's forward kinematics differentiated by hand; the
 * stacked, the single-point and the dynamics calls agree */
static void test_tree_tip_jacobian_closed_form(void **state) {
  drm_tree t = two_link();
  drm_tree_points p = tip_point();
  size_t nw = drm_tree_work_size(&t);
  double *w = malloc(nw * sizeof(double)), J[12], Js[12], a[6], M[4], h[2], g[2], Jd[12];
  uint64_t seed = 4;
  int trial, r;
  (void)state;
  assert_non_null(w);
  assert_int_equal(drm_tree_points_check(&t, &p), DRM_OK);
  for (trial = 0; trial < 50; ++trial) {
    double q[2], qd[2], s1, c1, s12, c12, w12;
    fill_random(&seed, 2, q);
    fill_random(&seed, 2, qd);
    q[0] *= PI, q[1] *= PI;
    s1 = sin(q[0]), c1 = cos(q[0]), s12 = sin(q[0] + q[1]), c12 = cos(q[0] + q[1]), w12 = qd[0] + qd[1];
    assert_int_equal(drm_tree_jacobian(&t, &p, 0, q, J, w, nw), DRM_OK);
    /* rows: x y z, then the angular x y z; column j at 6 j */
    assert_close(J[0], -L1 * s1 - L2 * s12);
    assert_close(J[1], L1 * c1 + L2 * c12);
    assert_close(J[6], -L2 * s12);
    assert_close(J[7], L2 * c12);
    for (r = 0; r < 2; ++r) {
      assert_close(J[2 + 6 * r], 0.0);
      assert_close(J[3 + 6 * r], 0.0);
      assert_close(J[4 + 6 * r], 0.0);
      assert_close(J[5 + 6 * r], 1.0);
    }
    assert_int_equal(drm_tree_jacobian_dot_qdot(&t, &p, 0, q, qd, a, w, nw), DRM_OK);
    assert_close(a[0], -L1 * c1 * qd[0] * qd[0] - L2 * c12 * w12 * w12);
    assert_close(a[1], -L1 * s1 * qd[0] * qd[0] - L2 * s12 * w12 * w12);
    for (r = 2; r < 6; ++r) assert_close(a[r], 0.0);
    assert_int_equal(drm_tree_jacobians(&t, &p, q, Js, w, nw), DRM_OK);
    assert_memory_equal(Js, J, sizeof J);
    assert_int_equal(drm_tree_dynamics(&t, &p, q, qd, M, h, g, Jd, w, nw), DRM_OK);
    assert_memory_equal(Jd, J, sizeof J);
  }
  free(w);
}

/* a table that is not a tree in order, an unknown kind, a NULL, nv out of range, a point on no
 * link, a short workspace and a kernel kind the loops do not compute: each a status */
static void test_tree_refuses_bad_tables(void **state) {
  drm_tree t = two_link(), bad;
  drm_tree_points p = tip_point(), badp;
  size_t nw = drm_tree_work_size(&t), nk = drm_tree_kernel_work_size(&t, &p, NULL);
  double *w = malloc((nk > nw ? nk : nw) * sizeof(double)), q[2] = {0.1, 0.2}, M[4], c[3];
  int parent_loop[2] = {-1, 1}, kind_bad[2] = {DRM_TREE_REVOLUTE_Z, DRM_TREE_PRISMATIC + 1}, link_bad[1] = {2};
  const double *in[1];
  double *out[1];
  (void)state;
  assert_non_null(w);
  assert_true(nw > 0);
  assert_int_equal(drm_tree_work_size(NULL), 0);
  assert_int_equal(drm_tree_check(NULL), DRM_ERR_NULL);
  bad = t;
  bad.parent = parent_loop;
  assert_int_equal(drm_tree_check(&bad), DRM_ERR_DIM);
  assert_int_equal(drm_tree_mass_matrix(&bad, q, M, w, nw), DRM_ERR_DIM);
  bad = t;
  bad.kind = kind_bad;
  assert_int_equal(drm_tree_check(&bad), DRM_ERR_DIM);
  bad = t;
  bad.mass = NULL;
  assert_int_equal(drm_tree_check(&bad), DRM_ERR_NULL);
  bad = t;
  bad.nv = 0;
  assert_int_equal(drm_tree_check(&bad), DRM_ERR_DIM);
  bad.nv = DRM_MAX_DIM + 1;
  assert_int_equal(drm_tree_check(&bad), DRM_ERR_DIM);
  badp = p;
  badp.link = link_bad;
  assert_int_equal(drm_tree_points_check(&t, &badp), DRM_ERR_DIM);
  assert_int_equal(drm_tree_mass_matrix(&t, q, M, w, nw - 1), DRM_ERR_WORKSPACE);
  assert_int_equal(drm_tree_mass_matrix(&t, NULL, M, w, nw), DRM_ERR_NULL);
  in[0] = q;
  out[0] = c;
  assert_true(nk > 0);
  assert_int_equal(drm_tree_kernel(&t, &p, NULL, DRM_KERNEL_CONTACT_DYNAMICS, -1, in, out, w, nk), DRM_ERR_NOT_FOUND);
  free(w);
}

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_tree_two_link_closed_form),
      cmocka_unit_test(test_tree_tip_jacobian_closed_form),
      cmocka_unit_test(test_tree_refuses_bad_tables),
  };
  return cmocka_run_group_tests(tests, NULL, NULL);
}
