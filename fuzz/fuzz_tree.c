/* fuzz_tree.c: runtime/tree.c's entry points (drm_tree_check, drm_tree_work_size, the loops and
 * the bodies halves) on tables made from the input: any nv, parents and joint kinds in and out of
 * range, NULL arrays, short workspaces.
 *
 * Beyond fuzz_common.h's checks: a table drm_tree_check refuses is refused by every call; a table
 * this harness knows to be bad (nv out of range, a parent not before its child, an unknown kind)
 * is refused by drm_tree_check; a short workspace never gives DRM_OK; with tame inputs (finite,
 * |x| <= 1e3) a DRM_OK output is finite, and the combined call gives its parts' bits. The point
 * calls (drm_tree_points_check, the Jacobians, J' q', MASS_JACOBIANS and DYNAMICS) on point tables
 * from the input too (point links in and out of range, NULL arrays): the same refusals, finite
 * outputs on tame inputs, and each combined call the same bits as the calls it combines. And
 * drm_tree_kernel, every kind (MASS_JACOBIANS_DIR with qd as the direction), uncoupled and on a coupling from the input (sources in and out of
 * range): the same refusals, finite outputs on tame inputs, and with the identity coupling the
 * same values as uncoupled. The kinematic kinds (point positions, link poses with and without turned
 * frames, the centre of mass, its Jacobian and J' q'; a coupling's coordinate joints absent, derived
 * or from the input) the same, and the centre of mass of a tree whose masses do not sum to > 0
 * refused with DRM_ERR_DOMAIN. */
#include "drm_model.h"
#include "fuzz_common.h"
#include "tree.h"

#define MAX_NV 12
#define MAX_PTS 4

static double tame(fz *f, int *wild) {
  double v = fz_double(f);
  if (!isfinite(v) || fabs(v) > 1e3) *wild = 1;
  return v;
}

static double *tame_block(fz *f, size_t count, int *wild) {
  size_t i;
  double *x = fz_out(count);
  for (i = 0; i < count; ++i) x[i] = tame(f, wild);
  return x;
}

/* drm_model.h's output sizes of a kind for v coordinates and rows Jacobian rows; the outputs' count */
static int kernel_sizes(int kind, size_t v, size_t rows, size_t *sz) {
  switch (kind) {
  case DRM_KERNEL_MASS_MATRIX: sz[0] = v * v; return 1;
  case DRM_KERNEL_BIAS: case DRM_KERNEL_GRAVITY: sz[0] = v; return 1;
  case DRM_KERNEL_POINT_POSITIONS: sz[0] = rows / 2; return 1; /* 3 npoints */
  case DRM_KERNEL_LINK_POSES: sz[0] = 12 * v; return 1;
  case DRM_KERNEL_COM: case DRM_KERNEL_COM_JACOBIAN_DOT_QDOT: sz[0] = 3; return 1;
  case DRM_KERNEL_COM_JACOBIAN: sz[0] = 3 * v; return 1;
  case DRM_KERNEL_JACOBIAN: sz[0] = 6 * v; return 1;
  case DRM_KERNEL_JACOBIAN_DOT_QDOT: sz[0] = 6; return 1;
  case DRM_KERNEL_JACOBIANS: sz[0] = rows * v; return 1;
  case DRM_KERNEL_MASS_JACOBIANS: case DRM_KERNEL_MASS_JACOBIANS_DIR: sz[0] = v * v, sz[1] = rows * v; return 2;
  case DRM_KERNEL_MASS_BIAS_GRAVITY: sz[0] = v * v, sz[1] = sz[2] = v; return 3;
  case DRM_KERNEL_DYNAMICS: sz[0] = v * v, sz[1] = sz[2] = v, sz[3] = rows * v; return 4;
  default: sz[0] = 0; return 1;
  }
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size) {
  fz f = {data, size};
  int nv = fz_dim(&f, 1, MAX_NV), n, i, st, bad = 0, wild = 0, short_ws = 0;
  int parent[MAX_NV], kind[MAX_NV], placed[MAX_NV];
  drm_tree t;
  size_t need, nwork;
  double *axis, *rot, *xyz, *mass, *com, *inertia, *frame, *q, *qd, *S, *B, *M, *h, *g, *M2, *h2, *g2, *work;
  double total = 0.0;
  uint8_t which;

  if (!fz_dim_valid(nv)) bad = 1;
  else if (nv > MAX_NV) nv = MAX_NV; /* a valid nv up to MAX_NV (beyond, the loops are only slower) */
  n = fz_dim_valid(nv) ? nv : 1; /* the arrays hold n; a bad nv is never read */
  for (i = 0; i < n; ++i) {
    uint8_t c = fz_u8(&f);
    parent[i] = c < 240 ? (i == 0 ? -1 : (int)(c % (uint8_t)(i + 1)) - 1) : (c % 2 ? i : -2);
    if (parent[i] >= i || parent[i] < -1) bad = 1;
    c = fz_u8(&f);
    kind[i] = c < 248 ? (int)(c % 8) : (c % 2 ? 8 : -1);
    if (kind[i] < 0 || kind[i] > 7) bad = 1;
    placed[i] = fz_u8(&f) & 1;
  }
  axis = tame_block(&f, 3 * (size_t)n, &wild);
  rot = tame_block(&f, 9 * (size_t)n, &wild);
  xyz = tame_block(&f, 3 * (size_t)n, &wild);
  mass = tame_block(&f, (size_t)n, &wild);
  com = tame_block(&f, 3 * (size_t)n, &wild);
  inertia = tame_block(&f, 6 * (size_t)n, &wild);
  for (i = 0; i < n; ++i) total += mass[i]; /* in joint order, as the centre of mass divides by it */
  t.name = "fuzz";
  t.nv = nv;
  t.parent = parent;
  t.kind = kind;
  t.placed = placed;
  t.axis = axis;
  t.rot = rot;
  t.xyz = xyz;
  t.mass = mass;
  t.com = com;
  t.inertia = inertia;
  t.armature = tame(&f, &wild);
  for (i = 0; i < 3; ++i) t.gravity[i] = tame(&f, &wild);
  t.frame = NULL; /* read from the input below, after what the seeds were made for */
  /* a NULL array: refused */
  which = fz_u8(&f);
  if (which >= 248) {
    bad = 1;
    switch (which % 4) {
    case 0: t.parent = NULL; break;
    case 1: t.kind = NULL; break;
    case 2: t.mass = NULL; break;
    default: t.axis = NULL; break;
    }
  }

  st = drm_tree_check(&t);
  fz_expect_error("drm_tree_check", st, bad, "a bad table");
  if (drm_tree_check(NULL) == DRM_OK) FZ_FAIL("drm_tree_check(NULL) returned DRM_OK");
  if (st != DRM_OK) bad = 1; /* every call must refuse what the check refuses */
  need = drm_tree_work_size(&t);
  if (fz_dim_valid(nv) && need == 0 && st == DRM_OK) FZ_FAIL("drm_tree_work_size 0 for a valid table");
  if (need > ((size_t)1 << 20)) need = 0; /* a bad nv's size: claim none, the calls refuse the table */
  nwork = fz_nwork(&f, need, &short_ws);
  work = fz_out(nwork);
  q = tame_block(&f, (size_t)n, &wild);
  qd = tame_block(&f, (size_t)n, &wild);
  S = tame_block(&f, 6 * (size_t)n, &wild);
  B = tame_block(&f, 10 * (size_t)n, &wild);
  M = fz_out((size_t)n * (size_t)n);
  h = fz_out((size_t)n);
  g = fz_out((size_t)n);
  M2 = fz_out((size_t)n * (size_t)n);
  h2 = fz_out((size_t)n);
  g2 = fz_out((size_t)n);
  {
    int fail = bad || short_ws, sM, sh, sg, sall;
    const char *why = bad ? "a bad table" : "a short workspace";
    size_t nn = (size_t)n * (size_t)n;
    sM = drm_tree_mass_matrix(&t, q, M, work, nwork);
    fz_expect_error("drm_tree_mass_matrix", sM, fail, why);
    sh = drm_tree_bias(&t, q, qd, h, work, nwork);
    fz_expect_error("drm_tree_bias", sh, fail, why);
    sg = drm_tree_gravity(&t, q, g, work, nwork);
    fz_expect_error("drm_tree_gravity", sg, fail, why);
    sall = drm_tree_mass_bias_gravity(&t, q, qd, M2, h2, g2, work, nwork);
    fz_expect_error("drm_tree_mass_bias_gravity", sall, fail, why);
    if (!wild && sM == DRM_OK) fz_expect_finite("drm_tree_mass_matrix", "M", nn, M);
    if (!wild && sh == DRM_OK) fz_expect_finite("drm_tree_bias", "h", (size_t)n, h);
    if (!wild && sg == DRM_OK) fz_expect_finite("drm_tree_gravity", "g", (size_t)n, g);
    if (!wild && sall == DRM_OK && sM == DRM_OK && sh == DRM_OK && sg == DRM_OK &&
        (memcmp(M, M2, nn * sizeof(double)) || memcmp(h, h2, (size_t)n * sizeof(double)) ||
         memcmp(g, g2, (size_t)n * sizeof(double))))
      FZ_FAIL("drm_tree_mass_bias_gravity differs from its three parts (nv %d)", nv);
    /* the NULL pointers of a call: refused */
    if (drm_tree_mass_matrix(&t, NULL, M, work, nwork) == DRM_OK ||
        drm_tree_bias(&t, q, NULL, h, work, nwork) == DRM_OK || drm_tree_gravity(&t, q, NULL, work, nwork) == DRM_OK ||
        drm_tree_mass_matrix(NULL, q, M, work, nwork) == DRM_OK)
      FZ_FAIL("a tree call returned DRM_OK with a NULL pointer");
    sM = drm_tree_mass_matrix_bodies(&t, S, B, M, work, nwork);
    fz_expect_error("drm_tree_mass_matrix_bodies", sM, fail, why);
    sh = drm_tree_bias_bodies(&t, S, B, qd, h, work, nwork);
    fz_expect_error("drm_tree_bias_bodies", sh, fail, why);
    sg = drm_tree_gravity_bodies(&t, S, B, g, work, nwork);
    fz_expect_error("drm_tree_gravity_bodies", sg, fail, why);
    if (!wild && sM == DRM_OK) fz_expect_finite("drm_tree_mass_matrix_bodies", "M", nn, M);
    if (!wild && sh == DRM_OK) fz_expect_finite("drm_tree_bias_bodies", "h", (size_t)n, h);
    if (!wild && sg == DRM_OK) fz_expect_finite("drm_tree_gravity_bodies", "g", (size_t)n, g);
  }
  {
    /* the named points */
    drm_tree_points pts;
    int plink[MAX_PTS], np, pbad = 0, fail, sJ, sMJ, sD, sall;
    uint8_t c = fz_u8(&f);
    double *off, *J, *J1, *a, *MJ, *JM, *JD;
    size_t rows, nn = (size_t)n * (size_t)n;
    np = c < 250 ? c % (MAX_PTS + 1) : 0;
    if (c >= 250) pbad = 1; /* below: a NULL array or a negative count */
    for (i = 0; i < MAX_PTS; ++i) {
      uint8_t l = fz_u8(&f);
      plink[i] = l < 240 ? (int)(l % (uint8_t)(n + 1)) - 1 : (l % 2 ? n : -2);
      if (i < np && (plink[i] < -1 || plink[i] >= n)) pbad = 1;
    }
    off = tame_block(&f, 3 * MAX_PTS, &wild);
    pts.npoints = np;
    pts.link = plink;
    pts.offset = off;
    if (c >= 250) {
      if (c % 2) pts.npoints = -1;
      else {
        pts.npoints = 1;
        pts.link = NULL;
      }
    }
    rows = 6 * (size_t)np;
    J = fz_out(rows * (size_t)n + 1);
    J1 = fz_out(6 * (size_t)n);
    a = fz_out(6);
    MJ = fz_out(nn);
    JM = fz_out(rows * (size_t)n + 1);
    JD = fz_out(rows * (size_t)n + 1);
    st = drm_tree_points_check(&t, &pts);
    fz_expect_error("drm_tree_points_check", st, bad || pbad, bad ? "a bad table" : "a bad point table");
    if (drm_tree_points_check(&t, NULL) == DRM_OK) FZ_FAIL("drm_tree_points_check(t, NULL) returned DRM_OK");
    fail = bad || pbad || short_ws;
    sJ = drm_tree_jacobians(&t, &pts, q, J, work, nwork);
    fz_expect_error("drm_tree_jacobians", sJ, fail, "a bad table, point table or workspace");
    if (!wild && sJ == DRM_OK) fz_expect_finite("drm_tree_jacobians", "J", rows * (size_t)n, J);
    for (i = 0; i < np; ++i) {
      int s1 = drm_tree_jacobian(&t, &pts, i, q, J1, work, nwork), s2, r, col;
      fz_expect_error("drm_tree_jacobian", s1, fail, "a bad table, point table or workspace");
      if (s1 == DRM_OK && sJ == DRM_OK)
        for (col = 0; col < n; ++col)
          for (r = 0; r < 6; ++r)
            if (memcmp(&J1[r + 6 * col], &J[6 * i + r + rows * col], sizeof(double)))
              FZ_FAIL("drm_tree_jacobian differs from drm_tree_jacobians' rows (point %d)", i);
      s2 = drm_tree_jacobian_dot_qdot(&t, &pts, i, q, qd, a, work, nwork);
      fz_expect_error("drm_tree_jacobian_dot_qdot", s2, fail, "a bad table, point table or workspace");
      if (!wild && s2 == DRM_OK) fz_expect_finite("drm_tree_jacobian_dot_qdot", "a", 6, a);
    }
    if (!fail && (drm_tree_jacobian(&t, &pts, np, q, J1, work, nwork) == DRM_OK ||
                  drm_tree_jacobian(&t, &pts, -1, q, J1, work, nwork) == DRM_OK ||
                  drm_tree_jacobian_dot_qdot(&t, &pts, np, q, qd, a, work, nwork) == DRM_OK ||
                  drm_tree_jacobian_dot_qdot(&t, &pts, 0, q, NULL, a, work, nwork) == DRM_OK))
      FZ_FAIL("a point call returned DRM_OK for a point out of range or a NULL qd");
    sMJ = drm_tree_mass_jacobians(&t, &pts, q, MJ, JM, work, nwork);
    fz_expect_error("drm_tree_mass_jacobians", sMJ, fail, "a bad table, point table or workspace");
    sD = drm_tree_dynamics(&t, &pts, q, qd, M2, h2, g2, JD, work, nwork);
    fz_expect_error("drm_tree_dynamics", sD, fail, "a bad table, point table or workspace");
    sall = drm_tree_mass_bias_gravity(&t, q, qd, M, h, g, work, nwork);
    if (!wild && sD == DRM_OK) {
      fz_expect_finite("drm_tree_dynamics", "M", nn, M2);
      fz_expect_finite("drm_tree_dynamics", "J", rows * (size_t)n, JD);
    }
    if (sMJ == DRM_OK && sJ == DRM_OK && sD == DRM_OK && sall == DRM_OK &&
        (memcmp(JM, J, rows * (size_t)n * sizeof(double)) || memcmp(JD, J, rows * (size_t)n * sizeof(double)) ||
         memcmp(MJ, M, nn * sizeof(double)) || memcmp(M2, M, nn * sizeof(double)) ||
         memcmp(h2, h, (size_t)n * sizeof(double)) || memcmp(g2, g, (size_t)n * sizeof(double))))
      FZ_FAIL("drm_tree_dynamics or drm_tree_mass_jacobians differs from the calls it combines (nv %d)", nv);
    if (!fail && (drm_tree_dynamics(&t, &pts, q, qd, M2, h2, g2, NULL, work, nwork) == DRM_OK ||
                  drm_tree_mass_jacobians(&t, &pts, q, MJ, NULL, work, nwork) == DRM_OK ||
                  drm_tree_jacobians(&t, NULL, q, J, work, nwork) == DRM_OK))
      FZ_FAIL("a point call returned DRM_OK with a NULL pointer");
    /* turned link frames, or the described ones */
    frame = tame_block(&f, 9 * (size_t)n, &wild);
    if (fz_u8(&f) & 1) t.frame = frame;
    {
      /* the kinematic quantities: the refusals of every call, DRM_ERR_DOMAIN for the centre of mass
       * of a tree without mass, finite outputs on tame inputs */
      const int tfail = bad || short_ws, massless = !(total > 0.0);
      double *P = fz_out(3 * (size_t)np + 1), *poses = fz_out(12 * (size_t)n), c[3], *Jc = fz_out(3 * (size_t)n), ac[3];
      int sP = drm_tree_point_positions(&t, &pts, q, P, work, nwork);
      int sX = drm_tree_link_poses(&t, q, poses, work, nwork);
      int sc = drm_tree_com(&t, q, c, work, nwork), sJc = drm_tree_com_jacobian(&t, q, Jc, work, nwork);
      int sa = drm_tree_com_jacobian_dot_qdot(&t, q, qd, ac, work, nwork);
      fz_expect_error("drm_tree_point_positions", sP, fail, "a bad table, point table or workspace");
      fz_expect_error("drm_tree_link_poses", sX, tfail, "a bad table or workspace");
      fz_expect_error("drm_tree_com", sc, tfail || massless, "a bad table or workspace, or no mass");
      fz_expect_error("drm_tree_com_jacobian", sJc, tfail || massless, "a bad table or workspace, or no mass");
      fz_expect_error("drm_tree_com_jacobian_dot_qdot", sa, tfail || massless, "a bad table or workspace, or no mass");
      if (!tfail && massless && (sc != DRM_ERR_DOMAIN || sJc != DRM_ERR_DOMAIN || sa != DRM_ERR_DOMAIN))
        FZ_FAIL("the centre of mass of a tree of total mass %g: %d %d %d, not DRM_ERR_DOMAIN", total, sc, sJc, sa);
      if (!wild && sP == DRM_OK) fz_expect_finite("drm_tree_point_positions", "P", 3 * (size_t)np, P);
      if (!wild && sX == DRM_OK) fz_expect_finite("drm_tree_link_poses", "poses", 12 * (size_t)n, poses);
      /* a total mass near 0 (masses that nearly cancel) makes the quotient as large as it likes */
      if (!wild && total >= 1e-6) {
        if (sc == DRM_OK) fz_expect_finite("drm_tree_com", "c", 3, c);
        if (sJc == DRM_OK) fz_expect_finite("drm_tree_com_jacobian", "Jc", 3 * (size_t)n, Jc);
        if (sa == DRM_OK) fz_expect_finite("drm_tree_com_jacobian_dot_qdot", "a", 3, ac);
      }
      if (!fail && (drm_tree_point_positions(&t, NULL, q, P, work, nwork) == DRM_OK ||
                    drm_tree_link_poses(&t, NULL, poses, work, nwork) == DRM_OK ||
                    drm_tree_com(&t, q, NULL, work, nwork) == DRM_OK ||
                    drm_tree_com_jacobian(NULL, q, Jc, work, nwork) == DRM_OK ||
                    drm_tree_com_jacobian_dot_qdot(&t, q, NULL, ac, work, nwork) == DRM_OK))
        FZ_FAIL("a kinematic call returned DRM_OK with a NULL pointer");
      free(P), free(poses), free(Jc);
    }
    {
      /* drm_tree_kernel: every kind, uncoupled, on the identity coupling and on one from the input */
      static const int kinds[] = {DRM_KERNEL_MASS_MATRIX, DRM_KERNEL_BIAS, DRM_KERNEL_GRAVITY,
                                  DRM_KERNEL_POINT_POSITIONS, DRM_KERNEL_LINK_POSES, DRM_KERNEL_COM,
                                  DRM_KERNEL_COM_JACOBIAN, DRM_KERNEL_COM_JACOBIAN_DOT_QDOT, DRM_KERNEL_JACOBIAN,
                                  DRM_KERNEL_JACOBIAN_DOT_QDOT, DRM_KERNEL_JACOBIANS, DRM_KERNEL_MASS_JACOBIANS,
                                  DRM_KERNEL_MASS_BIAS_GRAVITY, DRM_KERNEL_DYNAMICS, DRM_KERNEL_MASS_JACOBIANS_DIR,
                                  DRM_KERNEL_CONTACT_DYNAMICS};
      int src_id[MAX_NV], src_in[MAX_NV], joint_in[MAX_NV], nvc, cbad = 0, no_joint = 0, k, o;
      double one[MAX_NV], zero[MAX_NV], *mult = tame_block(&f, MAX_NV, &wild), *offs = tame_block(&f, MAX_NV, &wild);
      drm_tree_coupling cid, cin;
      size_t kw_id, kw_in, kw_none, knw;
      uint8_t cc = fz_u8(&f);
      nvc = 1 + cc % (uint8_t)n;
      for (i = 0; i < n; ++i) {
        uint8_t b = fz_u8(&f);
        src_id[i] = i, one[i] = 1.0, zero[i] = 0.0;
        src_in[i] = b < 240 ? b % nvc : (b % 2 ? nvc : -1);
        if (src_in[i] < 0 || src_in[i] >= nvc) cbad = 1;
      }
      cid.nv = n, cid.source = src_id, cid.multiplier = one, cid.offset = zero, cid.armature = 0.0, cid.joint = src_id;
      cin.nv = nvc, cin.source = src_in, cin.multiplier = mult, cin.offset = offs, cin.armature = tame(&f, &wild);
      /* the coordinates' tree joints: none (LINK_POSES refuses), each coordinate's first joint that
       * follows it one to one (-1, refused, where there is none), or bytes of the input */
      {
        const uint8_t how = fz_u8(&f);
        cin.joint = how < 64 ? NULL : joint_in;
        no_joint = how < 64;
        for (i = 0; i < nvc; ++i) {
          int j;
          joint_in[i] = -1;
          if (how < 224) {
            for (j = 0; j < n && joint_in[i] < 0; ++j)
              if (src_in[j] == i && mult[j] == 1.0 && offs[j] == 0.0) joint_in[i] = j;
          } else {
            joint_in[i] = (int)(fz_u8(&f) % (uint8_t)(n + 2)) - 1;
          }
          if (how >= 64 && !cbad &&
              (joint_in[i] < 0 || joint_in[i] >= n || src_in[joint_in[i]] != i || mult[joint_in[i]] != 1.0 ||
               offs[joint_in[i]] != 0.0))
            cbad = 1;
        }
      }
      if (cc >= 252) cbad = 1, cin.nv = cc % 2 ? n + 1 : 0;
      kw_none = drm_tree_kernel_work_size(&t, &pts, NULL);
      kw_id = drm_tree_kernel_work_size(&t, &pts, &cid);
      kw_in = drm_tree_kernel_work_size(&t, &pts, &cin);
      if (!bad && !pbad && (kw_none != drm_tree_work_size(&t) || kw_id <= kw_none || kw_in != kw_id))
        FZ_FAIL("drm_tree_kernel_work_size: %zu %zu %zu for work %zu", kw_none, kw_id, kw_in, drm_tree_work_size(&t));
      knw = kw_id > nwork ? kw_id : nwork;
      if (knw > ((size_t)1 << 22)) knw = 0;
      {
        double *kwork = fz_out(knw + 1), *o1[4], *o2[4], *o3[4];
        const double *in[2] = {q, qd};
        size_t sz[4];
        for (o = 0; o < 4; ++o) {
          o1[o] = fz_out(rows * (size_t)n + nn + 12 * (size_t)n + 6);
          o2[o] = fz_out(rows * (size_t)n + nn + 12 * (size_t)n + 6);
          o3[o] = fz_out(rows * (size_t)n + nn + 12 * (size_t)n + 6);
        }
        for (k = 0; k < (int)(sizeof kinds / sizeof kinds[0]); ++k) {
          const int kind = kinds[k], point = np > 0 ? (int)(cc % (uint8_t)np) : 0;
          const int per_point = kind == DRM_KERNEL_JACOBIAN || kind == DRM_KERNEL_JACOBIAN_DOT_QDOT;
          const int of_com = kind == DRM_KERNEL_COM || kind == DRM_KERNEL_COM_JACOBIAN ||
                             kind == DRM_KERNEL_COM_JACOBIAN_DOT_QDOT;
          const int known = kind != DRM_KERNEL_CONTACT_DYNAMICS && !(per_point && np == 0);
          int nout, s1, s2, s3, kn_in, kn_out;
          const int kfail = bad || pbad || !known || (of_com && !(total > 0.0));
          if ((drm_tree_kernel_arity(kind, &kn_in, &kn_out) == DRM_OK) != (kind != DRM_KERNEL_CONTACT_DYNAMICS))
            FZ_FAIL("drm_tree_kernel_arity: kind %d", kind);
          nout = kernel_sizes(kind, (size_t)n, rows, sz);
          s1 = drm_tree_kernel(&t, &pts, NULL, kind, point, in, o1, kwork, knw);
          s2 = drm_tree_kernel(&t, &pts, &cid, kind, point, in, o2, kwork, knw);
          s3 = drm_tree_kernel(&t, &pts, &cin, kind, point, in, o3, kwork, knw);
          fz_expect_error("drm_tree_kernel (uncoupled)", s1, kfail || knw < kw_none, "a bad table or kind");
          fz_expect_error("drm_tree_kernel (identity)", s2, kfail || knw < kw_id, "a bad table or kind");
          fz_expect_error("drm_tree_kernel (coupled)", s3,
                          kfail || cbad || knw < kw_id || (no_joint && kind == DRM_KERNEL_LINK_POSES),
                          "a bad coupling");
          if (!wild && s1 == DRM_OK && s2 == DRM_OK && !(of_com && total < 1e-6))
            for (o = 0; o < nout; ++o) {
              size_t e;
              for (e = 0; e < sz[o]; ++e)
                if (o1[o][e] != o2[o][e])
                  FZ_FAIL("drm_tree_kernel kind %d: the identity coupling differs from none (output %d, entry %zu)",
                          kind, o, e);
            }
          if (!wild && s3 == DRM_OK && !(of_com && total < 1e-6)) {
            size_t szc[4];
            kernel_sizes(kind, (size_t)cin.nv, rows, szc);
            for (o = 0; o < nout; ++o) fz_expect_finite("drm_tree_kernel (coupled)", "out", szc[o], o3[o]);
          }
        }
        if (!bad && !pbad && (drm_tree_kernel(&t, &pts, NULL, DRM_KERNEL_MASS_MATRIX, -1, NULL, o1, kwork, knw) == DRM_OK ||
                              drm_tree_kernel(&t, &pts, &cid, DRM_KERNEL_MASS_MATRIX, -1, in, o1, kwork, kw_id - 1) == DRM_OK))
          FZ_FAIL("drm_tree_kernel returned DRM_OK with NULL inputs or a short workspace");
        for (o = 0; o < 4; ++o) free(o1[o]), free(o2[o]), free(o3[o]);
        free(kwork);
      }
      free(mult), free(offs);
    }
    free(off), free(J), free(J1), free(a), free(MJ), free(JM), free(JD);
  }
  free(axis), free(rot), free(xyz), free(mass), free(com), free(inertia), free(frame), free(work);
  free(q), free(qd), free(S), free(B), free(M), free(h), free(g), free(M2), free(h2), free(g2);
  return 0;
}
