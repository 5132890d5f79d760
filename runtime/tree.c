/* tree.c: CRBA, RNEA, the Jacobians and the kinematic quantities as loops over a drm_tree table
 * (tree.h). */
#include "tree.h"

#include <math.h>
#include <string.h>

#include "drm_model.h"
#include "status.h"

/* doubles per joint in the work array, by part */
enum {
  W_R = 9,     /* link rotation, column-major */
  W_P = 3,     /* link frame origin */
  W_S = 6,     /* motion subspace (s_w, s_v) */
  W_BODY = 10, /* the link's inertia at the world origin: m, h = m c (3), I_O (xx yy zz xy xz yz) */
  W_COMP = 10, /* the subtree's, the same layout */
  W_VEL = 6,   /* spatial velocity (w, v) */
  W_ACC = 6,   /* spatial acceleration (alpha, a) */
  W_FORCE = 6, /* spatial force (n, f) */
  W_DCOMP = 10, /* the subtree inertia's derivative along a direction (drm_tree_mass_jacobians_dir) */
  W_JOINT = W_R + W_P + W_S + W_BODY + W_COMP + W_VEL + W_ACC + W_FORCE + W_DCOMP
};

/* the work array carved into its parts */
typedef struct {
  double *R, *p, *S, *body, *comp, *vel, *acc, *force, *dcomp;
} tree_work;

static tree_work carve(double *w, int nv) {
  tree_work k;
  const size_t n = (size_t)nv;
  k.R = w;
  k.p = k.R + W_R * n;
  k.S = k.p + W_P * n;
  k.body = k.S + W_S * n;
  k.comp = k.body + W_BODY * n;
  k.vel = k.comp + W_COMP * n;
  k.acc = k.vel + W_VEL * n;
  k.force = k.acc + W_ACC * n;
  k.dcomp = k.force + W_FORCE * n;
  return k;
}

int drm_tree_check(const drm_tree *t) {
  if (t == NULL || t->parent == NULL || t->kind == NULL || t->placed == NULL || t->axis == NULL || t->rot == NULL ||
      t->xyz == NULL || t->mass == NULL || t->com == NULL || t->inertia == NULL)
    return DRM_ERR_NULL;
  if (t->nv < 1 || t->nv > DRM_MAX_DIM) return DRM_ERR_DIM;
  for (int i = 0; i < t->nv; ++i) {
    if (t->parent[i] < -1 || t->parent[i] >= i) return DRM_ERR_DIM;
    if (t->kind[i] < DRM_TREE_REVOLUTE_X || t->kind[i] > DRM_TREE_PRISMATIC) return DRM_ERR_DIM;
  }
  return DRM_OK;
}

size_t drm_tree_work_size(const drm_tree *t) {
  if (t == NULL || t->nv < 1) return 0;
  return (size_t)W_JOINT * (size_t)t->nv;
}

static int check_call(const drm_tree *t, const void *a, const void *b, const double *work, size_t nwork) {
  if (t == NULL || a == NULL || b == NULL || work == NULL) return DRM_ERR_NULL;
  /* the whole table, every call: a parent at or after its child would send the loops up a cycle
   * for ever (fuzz_tree found it); O(nv), against the call's O(nv depth) */
  const int st = drm_tree_check(t);
  if (st != DRM_OK) return st;
  if (nwork < drm_tree_work_size(t)) return DRM_ERR_WORKSPACE;
  return DRM_OK;
}

/* ---- 3-vectors and 3 x 3 matrices (column-major) ---- */
static inline void cross(const double *a, const double *b, double *out) {
  out[0] = a[1] * b[2] - a[2] * b[1];
  out[1] = a[2] * b[0] - a[0] * b[2];
  out[2] = a[0] * b[1] - a[1] * b[0];
}

static inline double dot(const double *a, const double *b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }

/* out = A x */
static inline void mat_vec(const double *A, const double *x, double *out) {
  for (int r = 0; r < 3; ++r) out[r] = A[r] * x[0] + A[r + 3] * x[1] + A[r + 6] * x[2];
}

/* out = A B */
static inline void mat_mat(const double *A, const double *B, double *out) {
  for (int c = 0; c < 3; ++c) mat_vec(A, B + 3 * c, out + 3 * c);
}

/* ---- forward kinematics: every link's rotation, origin and motion subspace ---- */
static void kinematics_upto(const drm_tree *t, const double *q, tree_work *k, int n) {
  const double eye[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1};
  for (int i = 0; i < n; ++i) {
    const int par = t->parent[i];
    const double *Rp = par < 0 ? eye : k->R + W_R * par;
    double *R = k->R + W_R * i, *p = k->p + W_P * i, *S = k->S + W_S * i;
    double Rj[9], z[3];
    /* the joint frame: the parent's moved by the fixed placement */
    if (par < 0) {
      memcpy(p, t->xyz + 3 * i, sizeof(double) * 3);
    } else {
      mat_vec(Rp, t->xyz + 3 * i, p);
      for (int r = 0; r < 3; ++r) p[r] += k->p[W_P * par + r];
    }
    if (t->placed[i])
      mat_mat(Rp, t->rot + 9 * i, Rj);
    else
      memcpy(Rj, Rp, sizeof Rj);
    /* the child frame: the joint frame moved by q_i; the axis-aligned rotations touch two columns */
    const int kind = t->kind[i];
    if (kind == DRM_TREE_PRISMATIC) {
      memcpy(R, Rj, sizeof Rj);
      mat_vec(Rj, t->axis + 3 * i, z);
      for (int r = 0; r < 3; ++r) p[r] += z[r] * q[i];
    } else if (kind == DRM_TREE_REVOLUTE) {
      const double *a = t->axis + 3 * i;
      const double s = sin(q[i]), c1 = 1.0 - cos(q[i]);
      /* Rodrigues: I + s K + (1 - cos) K^2, K the cross-product matrix of a */
      const double K[9] = {0, a[2], -a[1], -a[2], 0, a[0], a[1], -a[0], 0};
      double K2[9], Rq[9];
      mat_mat(K, K, K2);
      for (int e = 0; e < 9; ++e) Rq[e] = eye[e] + s * K[e] + c1 * K2[e];
      mat_mat(Rj, Rq, R);
      mat_vec(Rj, a, z);
    } else {
      /* columns (u, v) of Rj turn in their plane; column w is the axis (about -e_w: by -q) */
      const int w = kind % 3, u = (w + 1) % 3, v = (w + 2) % 3;
      const double sign = kind < 3 ? 1.0 : -1.0;
      const double s = sign * sin(q[i]), c = cos(q[i]);
      const double *ju = Rj + 3 * u, *jv = Rj + 3 * v, *jw = Rj + 3 * w;
      double *ru = R + 3 * u, *rv = R + 3 * v, *rw = R + 3 * w;
      for (int r = 0; r < 3; ++r) {
        ru[r] = c * ju[r] + s * jv[r];
        rv[r] = c * jv[r] - s * ju[r];
        rw[r] = jw[r];
        z[r] = sign * jw[r];
      }
    }
    if (kind == DRM_TREE_PRISMATIC) {
      S[0] = S[1] = S[2] = 0.0;
      memcpy(S + 3, z, sizeof z);
    } else {
      memcpy(S, z, sizeof z);
      cross(p, z, S + 3);
    }
  }
}

/* every joint's: the Jacobians of a point on link n - 1 need only joints 0..n-1 (parents come first) */
static void kinematics(const drm_tree *t, const double *q, tree_work *k) { kinematics_upto(t, q, k, t->nv); }

/* every link's spatial inertia at the world origin: m, h = m c, I_O = R Ic R' + m (|c|^2 - c c') */
static void body_inertias(const drm_tree *t, tree_work *k) {
  for (int i = 0; i < t->nv; ++i) {
    const double *R = k->R + W_R * i, *I = t->inertia + 6 * i, *p = k->p + W_P * i;
    const double m = t->mass[i];
    double *b = k->body + W_BODY * i;
    double c[3];
    mat_vec(R, t->com + 3 * i, c);
    c[0] += p[0];
    c[1] += p[1];
    c[2] += p[2];
    /* A = R Ic, column by column (Ic symmetric: xx yy zz xy xz yz) */
    const double ic0[3] = {I[0], I[3], I[4]}, ic1[3] = {I[3], I[1], I[5]}, ic2[3] = {I[4], I[5], I[2]};
    double A0[3], A1[3], A2[3];
    mat_vec(R, ic0, A0);
    mat_vec(R, ic1, A1);
    mat_vec(R, ic2, A2);
    /* (A R')(r, s) = A0[r] R[s] + A1[r] R[s + 3] + A2[r] R[s + 6] */
#define ARt(r, s) (A0[r] * R[s] + A1[r] * R[(s) + 3] + A2[r] * R[(s) + 6])
    const double cc = dot(c, c);
    b[0] = m;
    b[1] = m * c[0];
    b[2] = m * c[1];
    b[3] = m * c[2];
    b[4] = ARt(0, 0) + m * (cc - c[0] * c[0]);
    b[5] = ARt(1, 1) + m * (cc - c[1] * c[1]);
    b[6] = ARt(2, 2) + m * (cc - c[2] * c[2]);
    b[7] = ARt(0, 1) - m * c[0] * c[1];
    b[8] = ARt(0, 2) - m * c[0] * c[2];
    b[9] = ARt(1, 2) - m * c[1] * c[2];
#undef ARt
  }
}

/* (n, f) = the inertia b applied to the motion (w, v): n = I_O w + h x v, f = m v - h x w */
static inline void apply_inertia(const double *b, const double *w, const double *v, double *n, double *f) {
  const double *h = b + 1, *I = b + 4;
  double hv[3], hw[3];
  cross(h, v, hv);
  cross(h, w, hw);
  n[0] = I[0] * w[0] + I[3] * w[1] + I[4] * w[2] + hv[0];
  n[1] = I[3] * w[0] + I[1] * w[1] + I[5] * w[2] + hv[1];
  n[2] = I[4] * w[0] + I[5] * w[1] + I[2] * w[2] + hv[2];
  for (int r = 0; r < 3; ++r) f[r] = b[0] * v[r] - hw[r];
}

/* the recursive half's inputs (the links' motion subspaces S, 6 x nv, and inertias at the world
 * origin, 10 x nv) and its scratch */
typedef struct {
  const double *S, *body;
  double *comp, *vel, *acc, *force;
} tree_dyn;

static tree_dyn dyn_of(const tree_work *k) {
  tree_dyn d;
  d.S = k->S;
  d.body = k->body;
  d.comp = k->comp;
  d.vel = k->vel;
  d.acc = k->acc;
  d.force = k->force;
  return d;
}

/* ---- CRBA ---- */
static void crba(const drm_tree *t, const tree_dyn *k, double *M) {
  const int nv = t->nv;
  memset(M, 0, sizeof(double) * (size_t)nv * (size_t)nv);
  memcpy(k->comp, k->body, sizeof(double) * W_BODY * (size_t)nv);
  for (int i = nv - 1; i >= 0; --i) {
    /* joint i's subtree is complete: its children have larger indices */
    const double *S = k->S + W_S * i;
    double *ci = k->comp + W_COMP * i;
    double F[6];
    apply_inertia(ci, S, S + 3, F, F + 3);
    M[i + i * nv] = dot(S, F) + dot(S + 3, F + 3) + t->armature;
    for (int j = t->parent[i]; j >= 0; j = t->parent[j]) {
      const double *Sj = k->S + W_S * j;
      const double mij = dot(Sj, F) + dot(Sj + 3, F + 3);
      M[i + j * nv] = mij;
      M[j + i * nv] = mij;
    }
    const int par = t->parent[i];
    if (par >= 0)
      for (int e = 0; e < W_COMP; ++e) k->comp[W_COMP * par + e] += ci[e];
  }
}

/* link i's spatial velocity V_i = V_parent + S_i q'_i and its acceleration at q'' = 0,
 * A_i = A_parent + S_i' q'_i with S_i' q'_i = V_parent x S_i q'_i (motion cross product; the world
 * is at rest), into vel and acc, from its parent's (already there: parents come first) */
static void velocity_step(const drm_tree *t, const double *Sall, double *vel, double *acc, const double *qd, int i) {
  const int par = t->parent[i];
  const double *S = Sall + W_S * i;
  double *V = vel + W_VEL * i, *A = acc + W_ACC * i;
  if (par < 0) {
    for (int e = 0; e < 6; ++e) {
      V[e] = S[e] * qd[i];
      A[e] = 0.0;
    }
    return;
  }
  const double *Vp = vel + W_VEL * par, *Ap = acc + W_ACC * par;
  double a[3], b[3], c[3];
  cross(Vp, S, a);
  cross(Vp, S + 3, b);
  cross(Vp + 3, S, c);
  for (int r = 0; r < 3; ++r) {
    V[r] = Vp[r] + S[r] * qd[i];
    V[3 + r] = Vp[3 + r] + S[3 + r] * qd[i];
    A[r] = Ap[r] + a[r] * qd[i];
    A[3 + r] = Ap[3 + r] + (b[r] + c[r]) * qd[i];
  }
}

/* ---- RNEA without gravity, q'' = 0: h ---- */
static void rnea_bias(const drm_tree *t, const tree_dyn *k, const double *qd, double *h) {
  const int nv = t->nv;
  for (int i = 0; i < nv; ++i) {
    double *V = k->vel + W_VEL * i, *A = k->acc + W_ACC * i;
    velocity_step(t, k->S, k->vel, k->acc, qd, i);
    /* the link's force: I a + v x* (I v) */
    const double *b = k->body + W_BODY * i;
    double *F = k->force + W_FORCE * i;
    double L[3], P[3], x1[3], x2[3], x3[3];
    apply_inertia(b, A, A + 3, F, F + 3);
    apply_inertia(b, V, V + 3, L, P);
    cross(V, L, x1);
    cross(V + 3, P, x2);
    cross(V, P, x3);
    for (int r = 0; r < 3; ++r) {
      F[r] += x1[r] + x2[r];
      F[3 + r] += x3[r];
    }
  }
  for (int i = nv - 1; i >= 0; --i) {
    const double *S = k->S + W_S * i, *F = k->force + W_FORCE * i;
    h[i] = dot(S, F) + dot(S + 3, F + 3);
    const int par = t->parent[i];
    if (par >= 0)
      for (int e = 0; e < 6; ++e) k->force[W_FORCE * par + e] += F[e];
  }
}

/* ---- gravity: at q' = 0 the links' only acceleration is the base's -gravity, so a subtree's force
 * needs its mass and first moment alone: (h x (-gravity), -m gravity). comp's first four entries
 * per joint hold each link's m and m c on entry; they are summed into subtrees here ---- */
static void gravity_backward(const drm_tree *t, const double *Sall, double *comp, double *g) {
  const double *grav = t->gravity;
  for (int i = t->nv - 1; i >= 0; --i) {
    const double *S = Sall + W_S * i, *ci = comp + W_COMP * i;
    double n[3];
    cross(grav, ci + 1, n); /* h x (-gravity) */
    g[i] = dot(S, n) - ci[0] * dot(S + 3, grav);
    const int par = t->parent[i];
    if (par >= 0)
      for (int e = 0; e < 4; ++e) comp[W_COMP * par + e] += ci[e];
  }
}

/* each link's m and m c from the kinematics alone (no inertia rotated) */
static void link_moments(const drm_tree *t, const tree_work *k) {
  for (int i = 0; i < t->nv; ++i) {
    const double *R = k->R + W_R * i, *p = k->p + W_P * i;
    const double m = t->mass[i];
    double *ci = k->comp + W_COMP * i, c[3];
    mat_vec(R, t->com + 3 * i, c);
    ci[0] = m;
    for (int r = 0; r < 3; ++r) ci[1 + r] = m * (p[r] + c[r]);
  }
}

/* M, h and g from the kinematics in k, sharing the links' world inertias */
static void mass_bias_gravity(const drm_tree *t, tree_work *k, const double *qd, double *M, double *h, double *g) {
  body_inertias(t, k);
  const tree_dyn d = dyn_of(k);
  rnea_bias(t, &d, qd, h);
  crba(t, &d, M);
  /* last: it overwrites the composite inertias */
  link_moments(t, k);
  gravity_backward(t, k->S, k->comp, g);
}

int drm_tree_mass_matrix(const drm_tree *t, const double *q, double *M, double *work, size_t nwork) {
  const int st = check_call(t, q, M, work, nwork);
  if (st != DRM_OK) return st;
  tree_work k = carve(work, t->nv);
  kinematics(t, q, &k);
  body_inertias(t, &k);
  const tree_dyn d = dyn_of(&k);
  crba(t, &d, M);
  return DRM_OK;
}

int drm_tree_bias(const drm_tree *t, const double *q, const double *qd, double *h, double *work, size_t nwork) {
  int st = check_call(t, q, h, work, nwork);
  if (st == DRM_OK && qd == NULL) st = DRM_ERR_NULL;
  if (st != DRM_OK) return st;
  tree_work k = carve(work, t->nv);
  kinematics(t, q, &k);
  body_inertias(t, &k);
  const tree_dyn d = dyn_of(&k);
  rnea_bias(t, &d, qd, h);
  return DRM_OK;
}

int drm_tree_gravity(const drm_tree *t, const double *q, double *g, double *work, size_t nwork) {
  const int st = check_call(t, q, g, work, nwork);
  if (st != DRM_OK) return st;
  tree_work k = carve(work, t->nv);
  kinematics(t, q, &k);
  link_moments(t, &k);
  gravity_backward(t, k.S, k.comp, g);
  return DRM_OK;
}

int drm_tree_mass_bias_gravity(const drm_tree *t, const double *q, const double *qd, double *M, double *h,
                               double *g, double *work, size_t nwork) {
  int st = check_call(t, q, M, work, nwork);
  if (st == DRM_OK && (qd == NULL || h == NULL || g == NULL)) st = DRM_ERR_NULL;
  if (st != DRM_OK) return st;
  tree_work k = carve(work, t->nv);
  kinematics(t, q, &k);
  mass_bias_gravity(t, &k, qd, M, h, g);
  return DRM_OK;
}

/* ---- the recursive halves alone, from S and the link inertias computed elsewhere ---- */
static int check_bodies(const drm_tree *t, const double *S, const double *B, const void *out, const double *work,
                        size_t nwork) {
  if (S == NULL || B == NULL) return DRM_ERR_NULL;
  return check_call(t, out, out, work, nwork);
}

static tree_dyn dyn_bodies(const drm_tree *t, const double *S, const double *B, double *work) {
  tree_work k = carve(work, t->nv);
  tree_dyn d = dyn_of(&k);
  d.S = S;
  d.body = B;
  return d;
}

int drm_tree_mass_matrix_bodies(const drm_tree *t, const double *S, const double *B, double *M, double *work,
                                size_t nwork) {
  const int st = check_bodies(t, S, B, M, work, nwork);
  if (st != DRM_OK) return st;
  const tree_dyn d = dyn_bodies(t, S, B, work);
  crba(t, &d, M);
  return DRM_OK;
}

int drm_tree_bias_bodies(const drm_tree *t, const double *S, const double *B, const double *qd, double *h,
                         double *work, size_t nwork) {
  int st = check_bodies(t, S, B, h, work, nwork);
  if (st == DRM_OK && qd == NULL) st = DRM_ERR_NULL;
  if (st != DRM_OK) return st;
  const tree_dyn d = dyn_bodies(t, S, B, work);
  rnea_bias(t, &d, qd, h);
  return DRM_OK;
}

int drm_tree_gravity_bodies(const drm_tree *t, const double *S, const double *B, double *g, double *work,
                            size_t nwork) {
  const int st = check_bodies(t, S, B, g, work, nwork);
  if (st != DRM_OK) return st;
  const tree_dyn d = dyn_bodies(t, S, B, work);
  for (int i = 0; i < t->nv; ++i) memcpy(d.comp + W_COMP * i, B + W_BODY * i, sizeof(double) * 4);
  gravity_backward(t, S, d.comp, g);
  return DRM_OK;
}

/* ---- the named points: Jacobians and J' q' (the same kinematics, nothing traced) ---- */
int drm_tree_points_check(const drm_tree *t, const drm_tree_points *pts) {
  const int st = drm_tree_check(t);
  if (st != DRM_OK) return st;
  if (pts == NULL) return DRM_ERR_NULL;
  if (pts->npoints < 0 || pts->npoints > DRM_TREE_MAX_POINTS) return DRM_ERR_DIM;
  if (pts->npoints == 0) return DRM_OK;
  if (pts->link == NULL || pts->offset == NULL) return DRM_ERR_NULL;
  for (int i = 0; i < pts->npoints; ++i)
    if (pts->link[i] < -1 || pts->link[i] >= t->nv) return DRM_ERR_DIM;
  return DRM_OK;
}

static int check_points(const drm_tree *t, const drm_tree_points *pts, int point, const void *a, const void *b,
                        const double *work, size_t nwork) {
  const int st = check_call(t, a, b, work, nwork);
  if (st != DRM_OK) return st;
  const int sp = drm_tree_points_check(t, pts);
  if (sp != DRM_OK) return sp;
  if (point < -1 || point >= pts->npoints) return DRM_ERR_DIM;
  return DRM_OK;
}

/* world position of a point at offset o in link l's frame (l >= 0) */
static void point_world(const tree_work *k, int l, const double *o, double *x) {
  mat_vec(k->R + W_R * l, o, x);
  for (int r = 0; r < 3; ++r) x[r] += k->p[W_P * l + r];
}

/* (u + w x x + w2 x y; w) for A = (w, u) and B = (w2, .): a point's acceleration (A a link's
 * acceleration, B its velocity, y the point's velocity), or a Jacobian column's derivative (A = S',
 * B = S, y = x') */
static void six_at(const double *A, const double *x, const double *B, const double *y, double *c) {
  double a[3], b[3];
  cross(A, x, a);
  cross(B, y, b);
  for (int r = 0; r < 3; ++r) {
    c[r] = A[3 + r] + a[r] + b[r];
    c[3 + r] = A[r];
  }
}

/* the velocity of the world point x on a link moving with the spatial velocity V = (w, v): v + w x x */
static void point_velocity(const double *V, const double *x, double *xd) {
  double wx[3];
  cross(V, x, wx);
  for (int r = 0; r < 3; ++r) xd[r] = V[3 + r] + wx[r];
}

/* point `i`'s 6 rows of J into J (leading dimension ld, nv columns, the rows from J[0]): on its
 * link's path column j is (s_v + s_w x x; s_w) (a prismatic joint's s_w is 0), elsewhere 0, which
 * the caller has written */
static void point_columns(const drm_tree *t, const drm_tree_points *pts, int i, const tree_work *k, double *J,
                          size_t ld) {
  const int l = pts->link[i];
  if (l < 0) return; /* the base does not move */
  double x[3];
  point_world(k, l, pts->offset + 3 * i, x);
  for (int j = l; j >= 0; j = t->parent[j]) {
    const double *S = k->S + W_S * j;
    double *c = J + ld * (size_t)j, wx[3];
    cross(S, x, wx);
    for (int r = 0; r < 3; ++r) {
      c[r] = S[3 + r] + wx[r];
      c[3 + r] = S[r];
    }
  }
}

/* every point's J, (6 npoints x nv) */
static void all_columns(const drm_tree *t, const drm_tree_points *pts, const tree_work *k, double *J) {
  const size_t rows = 6 * (size_t)pts->npoints;
  memset(J, 0, sizeof(double) * rows * (size_t)t->nv);
  for (int i = 0; i < pts->npoints; ++i) point_columns(t, pts, i, k, J + 6 * i, rows);
}

int drm_tree_jacobians(const drm_tree *t, const drm_tree_points *pts, const double *q, double *J, double *work,
                       size_t nwork) {
  const int st = check_points(t, pts, -1, q, J, work, nwork);
  if (st != DRM_OK) return st;
  tree_work k = carve(work, t->nv);
  kinematics(t, q, &k);
  all_columns(t, pts, &k, J);
  return DRM_OK;
}

int drm_tree_jacobian(const drm_tree *t, const drm_tree_points *pts, int point, const double *q, double *J,
                      double *work, size_t nwork) {
  int st = check_points(t, pts, point, q, J, work, nwork);
  if (st == DRM_OK && point < 0) st = DRM_ERR_DIM;
  if (st != DRM_OK) return st;
  tree_work k = carve(work, t->nv);
  kinematics_upto(t, q, &k, pts->link[point] + 1);
  memset(J, 0, sizeof(double) * 6 * (size_t)t->nv);
  point_columns(t, pts, point, &k, J, 6);
  return DRM_OK;
}

int drm_tree_jacobian_dot_qdot(const drm_tree *t, const drm_tree_points *pts, int point, const double *q,
                               const double *qd, double *a, double *work, size_t nwork) {
  int st = check_points(t, pts, point, q, a, work, nwork);
  if (st == DRM_OK && qd == NULL) st = DRM_ERR_NULL;
  if (st == DRM_OK && point < 0) st = DRM_ERR_DIM;
  if (st != DRM_OK) return st;
  const int l = pts->link[point];
  for (int r = 0; r < 6; ++r) a[r] = 0.0;
  if (l < 0) return DRM_OK;
  tree_work k = carve(work, t->nv);
  kinematics_upto(t, q, &k, l + 1);
  /* the links' spatial velocities (w, v) and their accelerations at q'' = 0, S' q' = v_parent x S q',
   * as rnea_bias's forward pass, for joints 0..l */
  for (int i = 0; i <= l; ++i) velocity_step(t, k.S, k.vel, k.acc, qd, i);
  /* the point's classical acceleration: a_o + alpha x x + w x (v_o + w x x) */
  const double *V = k.vel + W_VEL * l, *A = k.acc + W_ACC * l;
  double x[3], vx[3];
  point_world(&k, l, pts->offset + 3 * point, x);
  point_velocity(V, x, vx);
  six_at(A, x, V, vx, a);
  return DRM_OK;
}

int drm_tree_mass_jacobians(const drm_tree *t, const drm_tree_points *pts, const double *q, double *M, double *J,
                            double *work, size_t nwork) {
  int st = check_points(t, pts, -1, q, M, work, nwork);
  if (st == DRM_OK && J == NULL) st = DRM_ERR_NULL;
  if (st != DRM_OK) return st;
  tree_work k = carve(work, t->nv);
  kinematics(t, q, &k);
  all_columns(t, pts, &k, J);
  body_inertias(t, &k);
  const tree_dyn d = dyn_of(&k);
  crba(t, &d, M);
  return DRM_OK;
}

int drm_tree_dynamics(const drm_tree *t, const drm_tree_points *pts, const double *q, const double *qd, double *M,
                      double *h, double *g, double *J, double *work, size_t nwork) {
  int st = check_points(t, pts, -1, q, M, work, nwork);
  if (st == DRM_OK && (qd == NULL || h == NULL || g == NULL || J == NULL)) st = DRM_ERR_NULL;
  if (st != DRM_OK) return st;
  tree_work k = carve(work, t->nv);
  kinematics(t, q, &k);
  all_columns(t, pts, &k, J);
  mass_bias_gravity(t, &k, qd, M, h, g);
  return DRM_OK;
}

/* ---- derivatives along a direction v: dM[v] = sum_k v_k dM/dq_k and dJ[v] (MASS_JACOBIANS_DIR) ----
 * Moving q along v, link i moves with the spatial velocity V_i = sum over its path of S_j v_j, so
 * what is fixed to it changes as: S_i' = V_i x S_i (motion cross product); its inertia at the origin
 * (m, h, I_O)' = (0, m u + w x h, [w]x I_O - I_O [w]x + 2 (h.u) 1 - u h' - h u') with V_i = (w, u);
 * a point x on it, x' = u + w x x. CRBA's M_ij = S_j . (Ic_i S_i) and the Jacobian's columns
 * (s_v + s_w x x; s_w) are differentiated term by term. */

/* (w, u) x (a, b) for motion vectors: (w x a, w x b + u x a) */
static void motion_cross(const double *V, const double *S, double *out) {
  double x[3];
  cross(V, S, out);
  cross(V, S + 3, out + 3);
  cross(V + 3, S, x);
  for (int r = 0; r < 3; ++r) out[3 + r] += x[r];
}

/* the derivative of inertia b (m, h, I_O: xx yy zz xy xz yz) of a body moving with V = (w, u) */
static void inertia_rate(const double *b, const double *V, double *db) {
  const double m = b[0], *h = b + 1, *I = b + 4, *w = V, *u = V + 3;
  /* I_O as a full matrix, row-major (symmetric) */
  const double A[9] = {I[0], I[3], I[4], I[3], I[1], I[5], I[4], I[5], I[2]};
  double WA[9], hu = dot(h, u), wh[3];
  /* ([w]x A)(r, c) = (w x A_col c)(r) */
  for (int c = 0; c < 3; ++c) {
    const double col[3] = {A[c], A[3 + c], A[6 + c]};
    double x[3];
    cross(w, col, x);
    for (int r = 0; r < 3; ++r) WA[3 * r + c] = x[r];
  }
  /* [w]x A - A [w]x = WA + WA' (A symmetric, [w]x skew) */
#define DI(r, c) (WA[3 * (r) + (c)] + WA[3 * (c) + (r)] - u[r] * h[c] - h[r] * u[c] + ((r) == (c) ? 2.0 * hu : 0.0))
  cross(w, h, wh);
  db[0] = 0.0;
  for (int r = 0; r < 3; ++r) db[1 + r] = m * u[r] + wh[r];
  db[4] = DI(0, 0);
  db[5] = DI(1, 1);
  db[6] = DI(2, 2);
  db[7] = DI(0, 1);
  db[8] = DI(0, 2);
  db[9] = DI(1, 2);
#undef DI
}

int drm_tree_mass_jacobians_dir(const drm_tree *t, const drm_tree_points *pts, const double *q, const double *v,
                                double *dM, double *dJ, double *work, size_t nwork) {
  int st = check_points(t, pts, -1, q, dM, work, nwork);
  if (st == DRM_OK && (v == NULL || dJ == NULL)) st = DRM_ERR_NULL;
  if (st != DRM_OK) return st;
  const int nv = t->nv;
  tree_work k = carve(work, nv);
  kinematics(t, q, &k);
  body_inertias(t, &k);
  /* the links' velocities along v (vel) and their subspaces' rates (acc) */
  for (int i = 0; i < nv; ++i) {
    const int par = t->parent[i];
    const double *S = k.S + W_S * i;
    double *V = k.vel + W_VEL * i;
    for (int e = 0; e < 6; ++e) V[e] = (par < 0 ? 0.0 : k.vel[W_VEL * par + e]) + S[e] * v[i];
    motion_cross(V, S, k.acc + W_ACC * i);
  }
  /* composite inertias and their rates, leaves first */
  memcpy(k.comp, k.body, sizeof(double) * W_BODY * (size_t)nv);
  for (int i = 0; i < nv; ++i) inertia_rate(k.body + W_BODY * i, k.vel + W_VEL * i, k.dcomp + W_DCOMP * i);
  memset(dM, 0, sizeof(double) * (size_t)nv * (size_t)nv);
  for (int i = nv - 1; i >= 0; --i) {
    const double *S = k.S + W_S * i, *dS = k.acc + W_ACC * i, *ci = k.comp + W_COMP * i, *dci = k.dcomp + W_DCOMP * i;
    double F[6], dF[6], a[6], b[6];
    apply_inertia(ci, S, S + 3, F, F + 3);
    apply_inertia(dci, S, S + 3, a, a + 3);
    apply_inertia(ci, dS, dS + 3, b, b + 3);
    for (int e = 0; e < 6; ++e) dF[e] = a[e] + b[e];
    dM[i + i * nv] = dot(dS, F) + dot(dS + 3, F + 3) + dot(S, dF) + dot(S + 3, dF + 3);
    for (int j = t->parent[i]; j >= 0; j = t->parent[j]) {
      const double *Sj = k.S + W_S * j, *dSj = k.acc + W_ACC * j;
      const double x = dot(dSj, F) + dot(dSj + 3, F + 3) + dot(Sj, dF) + dot(Sj + 3, dF + 3);
      dM[i + j * nv] = x;
      dM[j + i * nv] = x;
    }
    const int par = t->parent[i];
    if (par >= 0)
      for (int e = 0; e < W_COMP; ++e) {
        k.comp[W_COMP * par + e] += ci[e];
        k.dcomp[W_DCOMP * par + e] += dci[e];
      }
  }
  /* the Jacobians' rates: column j on point i's path, (s_v' + s_w' x x + s_w x x'; s_w') */
  const size_t rows = 6 * (size_t)pts->npoints;
  memset(dJ, 0, sizeof(double) * rows * (size_t)nv);
  for (int i = 0; i < pts->npoints; ++i) {
    const int l = pts->link[i];
    if (l < 0) continue;
    const double *Vl = k.vel + W_VEL * l;
    double x[3], xd[3];
    point_world(&k, l, pts->offset + 3 * i, x);
    point_velocity(Vl, x, xd);
    for (int j = l; j >= 0; j = t->parent[j]) {
      six_at(k.acc + W_ACC * j, x, k.S + W_S * j, xd, dJ + 6 * (size_t)i + rows * (size_t)j);
    }
  }
  return DRM_OK;
}

/* ---- the kinematic quantities: the points' positions, the links' poses, the centre of mass ---- */
int drm_tree_point_positions(const drm_tree *t, const drm_tree_points *pts, const double *q, double *P, double *work,
                             size_t nwork) {
  const int st = check_points(t, pts, -1, q, P, work, nwork);
  if (st != DRM_OK) return st;
  tree_work k = carve(work, t->nv);
  /* the kinematics up to the last point's link only (parents come first) */
  int n = 0;
  for (int i = 0; i < pts->npoints; ++i)
    if (pts->link[i] + 1 > n) n = pts->link[i] + 1;
  kinematics_upto(t, q, &k, n);
  for (int i = 0; i < pts->npoints; ++i) {
    double *x = P + 3 * (size_t)i;
    if (pts->link[i] < 0)
      memcpy(x, pts->offset + 3 * i, sizeof(double) * 3); /* the base does not move */
    else
      point_world(&k, pts->link[i], pts->offset + 3 * i, x);
  }
  return DRM_OK;
}

int drm_tree_link_poses(const drm_tree *t, const double *q, double *poses, double *work, size_t nwork) {
  const int st = check_call(t, q, poses, work, nwork);
  if (st != DRM_OK) return st;
  tree_work k = carve(work, t->nv);
  kinematics(t, q, &k);
  for (int i = 0; i < t->nv; ++i) {
    double *c = poses + 12 * (size_t)i;
    const double *R = k.R + W_R * i;
    memcpy(c, k.p + W_P * i, sizeof(double) * 3);
    /* a frame turned onto a general axis is turned back: the kernels report the described link frame */
    if (t->frame != NULL)
      mat_mat(R, t->frame + 9 * i, c + 3);
    else
      memcpy(c + 3, R, sizeof(double) * 9);
  }
  return DRM_OK;
}

/* the links' total mass, summed in joint order: what the centre of mass is divided by */
static double total_mass(const drm_tree *t) {
  double m = 0.0;
  for (int i = 0; i < t->nv; ++i) m += t->mass[i];
  return m;
}

/* the checks of the centre of mass's calls, then the kinematics; *mt the total mass */
static int com_setup(const drm_tree *t, const double *q, const void *out, double *work, size_t nwork, tree_work *k,
                     double *mt) {
  const int st = check_call(t, q, out, work, nwork);
  if (st != DRM_OK) return st;
  *mt = total_mass(t);
  /* no mass anywhere (a kinematics-only robot), or masses that cancel: no centre of mass, rather
   * than 0 / 0 */
  if (!(*mt > 0.0)) return DRM_ERR_DOMAIN;
  *k = carve(work, t->nv);
  kinematics(t, q, k);
  return DRM_OK;
}

int drm_tree_com(const drm_tree *t, const double *q, double *c, double *work, size_t nwork) {
  tree_work k;
  double mt, h[3] = {0.0, 0.0, 0.0};
  const int st = com_setup(t, q, c, work, nwork, &k, &mt);
  if (st != DRM_OK) return st;
  link_moments(t, &k);
  for (int i = 0; i < t->nv; ++i)
    for (int r = 0; r < 3; ++r) h[r] += k.comp[W_COMP * i + 1 + r];
  for (int r = 0; r < 3; ++r) c[r] = h[r] / mt;
  return DRM_OK;
}

/* column i of Jc from joint i's subtree's mass m and first moment h, as codegen/dynamics.py's
 * com_jacobian: z x (h - m o) / total about a revolute axis z through o, z m / total along a
 * prismatic one */
int drm_tree_com_jacobian(const drm_tree *t, const double *q, double *Jc, double *work, size_t nwork) {
  tree_work k;
  double mt;
  const int st = com_setup(t, q, Jc, work, nwork, &k, &mt);
  if (st != DRM_OK) return st;
  link_moments(t, &k);
  /* subtrees leaves first: joint i's is complete when its turn comes (its children come after it) */
  for (int i = t->nv - 1; i >= 0; --i) {
    const double *ci = k.comp + W_COMP * i, *S = k.S + W_S * i;
    double *col = Jc + 3 * (size_t)i;
    if (t->kind[i] == DRM_TREE_PRISMATIC) {
      for (int r = 0; r < 3; ++r) col[r] = S[3 + r] * (ci[0] / mt);
    } else {
      const double *o = k.p + W_P * i;
      double d[3];
      for (int r = 0; r < 3; ++r) d[r] = ci[1 + r] - ci[0] * o[r];
      cross(S, d, col);
      for (int r = 0; r < 3; ++r) col[r] /= mt;
    }
    const int par = t->parent[i];
    if (par >= 0)
      for (int e = 0; e < 4; ++e) k.comp[W_COMP * par + e] += ci[e];
  }
  return DRM_OK;
}

int drm_tree_com_jacobian_dot_qdot(const drm_tree *t, const double *q, const double *qd, double *a, double *work,
                                   size_t nwork) {
  tree_work k;
  double mt, acc[3] = {0.0, 0.0, 0.0};
  if (qd == NULL) return DRM_ERR_NULL;
  const int st = com_setup(t, q, a, work, nwork, &k, &mt);
  if (st != DRM_OK) return st;
  /* each link's centre of mass's classical acceleration at q'' = 0, weighted by its mass, as
   * codegen/dynamics.py's com_jacobian_dot_qdot */
  for (int i = 0; i < t->nv; ++i) {
    double x[3], vx[3], c6[6];
    velocity_step(t, k.S, k.vel, k.acc, qd, i);
    point_world(&k, i, t->com + 3 * i, x);
    point_velocity(k.vel + W_VEL * i, x, vx);
    six_at(k.acc + W_ACC * i, x, k.vel + W_VEL * i, vx, c6);
    for (int r = 0; r < 3; ++r) acc[r] += t->mass[i] * c6[r];
  }
  for (int r = 0; r < 3; ++r) a[r] = acc[r] / mt;
  return DRM_OK;
}

/* ---- one kernel of drm_model.h's kinds, on coupled coordinates (URDF mimic joints) or the tree's ---- */
int drm_tree_coupling_check(const drm_tree *t, const drm_tree_coupling *c) {
  const int st = drm_tree_check(t);
  if (st != DRM_OK) return st;
  if (c == NULL || c->source == NULL || c->multiplier == NULL || c->offset == NULL) return DRM_ERR_NULL;
  if (c->nv < 1 || c->nv > t->nv) return DRM_ERR_DIM;
  for (int j = 0; j < t->nv; ++j)
    if (c->source[j] < 0 || c->source[j] >= c->nv) return DRM_ERR_DIM;
  if (c->joint != NULL)
    for (int i = 0; i < c->nv; ++i) {
      const int j = c->joint[i];
      if (j < 0 || j >= t->nv || c->source[j] != i || c->multiplier[j] != 1.0 || c->offset[j] != 0.0)
        return DRM_ERR_DIM;
    }
  return DRM_OK;
}

/* rows of the coupled call's one block for a (rows x t->nv) output: the points' J (6 npoints), the
 * links' poses (12) or the centre of mass's Jc (3) */
static size_t coupled_rows(const drm_tree_points *p) {
  const size_t rows = 6 * (size_t)p->npoints;
  return rows > 12 ? rows : 12;
}

/* the coupled call's scratch before the tree's own work: q and qd of the tree, and its outputs */
static size_t coupled_head(const drm_tree *t, const drm_tree_points *p) {
  const size_t n = (size_t)t->nv;
  return 2 * n + n * n + 2 * n + coupled_rows(p) * n + 6;
}

size_t drm_tree_kernel_work_size(const drm_tree *t, const drm_tree_points *p, const drm_tree_coupling *c) {
  if (drm_tree_points_check(t, p) != DRM_OK) return 0;
  return drm_tree_work_size(t) + (c == NULL ? 0 : coupled_head(t, p));
}

static int kernel_outputs(int kind) {
  switch (kind) {
  case DRM_KERNEL_MASS_MATRIX: case DRM_KERNEL_BIAS: case DRM_KERNEL_GRAVITY: case DRM_KERNEL_POINT_POSITIONS:
  case DRM_KERNEL_LINK_POSES: case DRM_KERNEL_COM: case DRM_KERNEL_COM_JACOBIAN:
  case DRM_KERNEL_COM_JACOBIAN_DOT_QDOT: case DRM_KERNEL_JACOBIAN: case DRM_KERNEL_JACOBIAN_DOT_QDOT:
  case DRM_KERNEL_JACOBIANS: return 1;
  case DRM_KERNEL_MASS_JACOBIANS: case DRM_KERNEL_MASS_JACOBIANS_DIR: return 2;
  case DRM_KERNEL_MASS_BIAS_GRAVITY: return 3;
  case DRM_KERNEL_DYNAMICS: return 4;
  default: return 0;
  }
}

static int kernel_has_qd(int kind) {
  return kind == DRM_KERNEL_BIAS || kind == DRM_KERNEL_JACOBIAN_DOT_QDOT || kind == DRM_KERNEL_DYNAMICS ||
         kind == DRM_KERNEL_MASS_BIAS_GRAVITY || kind == DRM_KERNEL_MASS_JACOBIANS_DIR ||
         kind == DRM_KERNEL_COM_JACOBIAN_DOT_QDOT;
}

int drm_tree_kernel_arity(int kind, int *n_in, int *n_out) {
  if (n_in == NULL || n_out == NULL) return DRM_ERR_NULL;
  *n_out = kernel_outputs(kind);
  *n_in = *n_out == 0 ? 0 : 1 + kernel_has_qd(kind);
  return *n_out == 0 ? DRM_ERR_NOT_FOUND : DRM_OK;
}

/* the tree's call itself: in/out in the tree's joints */
static int tree_kernel(const drm_tree *t, const drm_tree_points *p, int kind, int point, const double *q,
                       const double *qd, double *const *out, double *work, size_t nwork) {
  switch (kind) {
  case DRM_KERNEL_MASS_MATRIX: return drm_tree_mass_matrix(t, q, out[0], work, nwork);
  case DRM_KERNEL_BIAS: return drm_tree_bias(t, q, qd, out[0], work, nwork);
  case DRM_KERNEL_GRAVITY: return drm_tree_gravity(t, q, out[0], work, nwork);
  case DRM_KERNEL_POINT_POSITIONS: return drm_tree_point_positions(t, p, q, out[0], work, nwork);
  case DRM_KERNEL_LINK_POSES: return drm_tree_link_poses(t, q, out[0], work, nwork);
  case DRM_KERNEL_COM: return drm_tree_com(t, q, out[0], work, nwork);
  case DRM_KERNEL_COM_JACOBIAN: return drm_tree_com_jacobian(t, q, out[0], work, nwork);
  case DRM_KERNEL_COM_JACOBIAN_DOT_QDOT: return drm_tree_com_jacobian_dot_qdot(t, q, qd, out[0], work, nwork);
  case DRM_KERNEL_JACOBIAN: return drm_tree_jacobian(t, p, point, q, out[0], work, nwork);
  case DRM_KERNEL_JACOBIAN_DOT_QDOT: return drm_tree_jacobian_dot_qdot(t, p, point, q, qd, out[0], work, nwork);
  case DRM_KERNEL_JACOBIANS: return drm_tree_jacobians(t, p, q, out[0], work, nwork);
  case DRM_KERNEL_MASS_JACOBIANS: return drm_tree_mass_jacobians(t, p, q, out[0], out[1], work, nwork);
  case DRM_KERNEL_MASS_JACOBIANS_DIR: return drm_tree_mass_jacobians_dir(t, p, q, qd, out[0], out[1], work, nwork);
  case DRM_KERNEL_MASS_BIAS_GRAVITY:
    return drm_tree_mass_bias_gravity(t, q, qd, out[0], out[1], out[2], work, nwork);
  case DRM_KERNEL_DYNAMICS: return drm_tree_dynamics(t, p, q, qd, out[0], out[1], out[2], out[3], work, nwork);
  default: return DRM_ERR_NOT_FOUND;
  }
}

/* M = T' Mt T + armature I (dM = T' dMt T: armature 0), symmetric by construction (the upper
 * triangle summed, then mirrored) */
static void couple_mass(const drm_tree *t, const drm_tree_coupling *c, const double *Mt, double armature, double *M) {
  const int n = t->nv, v = c->nv;
  memset(M, 0, sizeof(double) * (size_t)v * (size_t)v);
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) {
      int a = c->source[i], b = c->source[j];
      if (a > b) continue; /* the lower triangle: mirrored below */
      if (a == b && i > j) continue; /* a diagonal entry's pairs (i, j) and (j, i): both counted once each */
      const double x = c->multiplier[i] * c->multiplier[j] * Mt[i + (size_t)n * j];
      M[a + (size_t)v * b] += (a == b && i != j) ? 2.0 * x : x;
    }
  for (int b = 0; b < v; ++b) {
    M[b + (size_t)v * b] += armature;
    for (int a = 0; a < b; ++a) M[b + (size_t)v * a] = M[a + (size_t)v * b];
  }
}

/* f = T' ft (generalized forces) */
static void couple_force(const drm_tree *t, const drm_tree_coupling *c, const double *ft, double *f) {
  memset(f, 0, sizeof(double) * (size_t)c->nv);
  for (int j = 0; j < t->nv; ++j) f[c->source[j]] += c->multiplier[j] * ft[j];
}

/* J = Jt T, rows rows each */
static void couple_columns(const drm_tree *t, const drm_tree_coupling *c, size_t rows, const double *Jt, double *J) {
  memset(J, 0, sizeof(double) * rows * (size_t)c->nv);
  for (int j = 0; j < t->nv; ++j) {
    double *col = J + rows * (size_t)c->source[j];
    const double *src = Jt + rows * (size_t)j, m = c->multiplier[j];
    for (size_t r = 0; r < rows; ++r) col[r] += m * src[r];
  }
}

int drm_tree_kernel(const drm_tree *t, const drm_tree_points *p, const drm_tree_coupling *c, int kind, int point,
                    const double *const *in, double *const *out, double *work, size_t nwork) {
  const int nout = kernel_outputs(kind);
  if (in == NULL || out == NULL || work == NULL || in[0] == NULL || (kernel_has_qd(kind) && in[1] == NULL))
    return DRM_ERR_NULL;
  for (int k = 0; k < nout; ++k)
    if (out[k] == NULL) return DRM_ERR_NULL;
  const double *qd = kernel_has_qd(kind) ? in[1] : NULL;
  int st = drm_tree_points_check(t, p);
  if (st != DRM_OK) return st;
  if (nout == 0) return DRM_ERR_NOT_FOUND;
  if (c == NULL) return tree_kernel(t, p, kind, point, in[0], qd, out, work, nwork);
  st = drm_tree_coupling_check(t, c);
  if (st != DRM_OK) return st;
  /* the coordinates' own joints, which LINK_POSES reports */
  if (kind == DRM_KERNEL_LINK_POSES && c->joint == NULL) return DRM_ERR_NULL;
  if (nwork < drm_tree_kernel_work_size(t, p, c)) return DRM_ERR_WORKSPACE;
  const size_t n = (size_t)t->nv, np = (size_t)p->npoints;
  double *qt = work, *qdt = qt + n, *Mt = qdt + n, *ht = Mt + n * n, *gt = ht + n, *Jt = gt + n;
  double *at = Jt + coupled_rows(p) * n, *tw = at + 6;
  for (size_t j = 0; j < n; ++j) {
    qt[j] = c->multiplier[j] * in[0][c->source[j]] + c->offset[j];
    qdt[j] = qd == NULL ? 0.0 : c->multiplier[j] * qd[c->source[j]];
  }
  double *tout[4];
  switch (kind) {
  case DRM_KERNEL_MASS_MATRIX: tout[0] = Mt; break;
  case DRM_KERNEL_BIAS: tout[0] = ht; break;
  case DRM_KERNEL_GRAVITY: tout[0] = gt; break;
  case DRM_KERNEL_JACOBIAN: case DRM_KERNEL_JACOBIANS: case DRM_KERNEL_LINK_POSES: case DRM_KERNEL_COM_JACOBIAN:
    tout[0] = Jt;
    break;
  /* J' q' and Jc' q' are the tree's at (T q + c, T q'); the positions the tree's at T q + c */
  case DRM_KERNEL_JACOBIAN_DOT_QDOT: case DRM_KERNEL_COM_JACOBIAN_DOT_QDOT: case DRM_KERNEL_POINT_POSITIONS:
  case DRM_KERNEL_COM:
    tout[0] = out[0];
    break;
  case DRM_KERNEL_MASS_JACOBIANS: case DRM_KERNEL_MASS_JACOBIANS_DIR: tout[0] = Mt, tout[1] = Jt; break;
  case DRM_KERNEL_MASS_BIAS_GRAVITY: tout[0] = Mt, tout[1] = ht, tout[2] = gt; break;
  default: tout[0] = Mt, tout[1] = ht, tout[2] = gt, tout[3] = Jt; break; /* DYNAMICS */
  }
  st = tree_kernel(t, p, kind, point, qt, qdt, tout, tw, nwork - (size_t)(tw - work));
  if (st != DRM_OK) return st;
  switch (kind) {
  case DRM_KERNEL_MASS_MATRIX: couple_mass(t, c, Mt, c->armature, out[0]); break;
  case DRM_KERNEL_BIAS: couple_force(t, c, ht, out[0]); break;
  case DRM_KERNEL_GRAVITY: couple_force(t, c, gt, out[0]); break;
  case DRM_KERNEL_JACOBIAN: couple_columns(t, c, 6, Jt, out[0]); break;
  case DRM_KERNEL_JACOBIANS: couple_columns(t, c, 6 * np, Jt, out[0]); break;
  case DRM_KERNEL_COM_JACOBIAN: couple_columns(t, c, 3, Jt, out[0]); break;
  case DRM_KERNEL_LINK_POSES:
    for (int i = 0; i < c->nv; ++i) memcpy(out[0] + 12 * (size_t)i, Jt + 12 * (size_t)c->joint[i], sizeof(double) * 12);
    break;
  case DRM_KERNEL_JACOBIAN_DOT_QDOT: case DRM_KERNEL_COM_JACOBIAN_DOT_QDOT: case DRM_KERNEL_POINT_POSITIONS:
  case DRM_KERNEL_COM:
    break;
  case DRM_KERNEL_MASS_JACOBIANS:
    couple_mass(t, c, Mt, c->armature, out[0]);
    couple_columns(t, c, 6 * np, Jt, out[1]);
    break;
  case DRM_KERNEL_MASS_JACOBIANS_DIR:
    couple_mass(t, c, Mt, 0.0, out[0]);
    couple_columns(t, c, 6 * np, Jt, out[1]);
    break;
  case DRM_KERNEL_MASS_BIAS_GRAVITY:
    couple_mass(t, c, Mt, c->armature, out[0]);
    couple_force(t, c, ht, out[1]);
    couple_force(t, c, gt, out[2]);
    break;
  default:
    couple_mass(t, c, Mt, c->armature, out[0]);
    couple_force(t, c, ht, out[1]);
    couple_force(t, c, gt, out[2]);
    couple_columns(t, c, 6 * np, Jt, out[3]);
    break;
  }
  return DRM_OK;
}
