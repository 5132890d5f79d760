/* fuzz_tree.c: runtime/tree.c's entry points (drm_tree_check, drm_tree_work_size, the loops and
 * the bodies halves) on tables made from the input: any nv, parents and joint kinds in and out of
 * range, NULL arrays, short workspaces.
 *
 * Beyond fuzz_common.h's checks: a table drm_tree_check refuses is refused by every call; a table
 * this harness knows to be bad (nv out of range, a parent not before its child, an unknown kind)
 * is refused by drm_tree_check; a short workspace never gives DRM_OK; with tame inputs (finite,
 * |x| <= 1e3) a DRM_OK output is finite, and the combined call gives its parts' bits. */
#include "fuzz_common.h"
#include "tree.h"

#define MAX_NV 12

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

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size) {
  fz f = {data, size};
  int nv = fz_dim(&f, 1, MAX_NV), n, i, st, bad = 0, wild = 0, short_ws = 0;
  int parent[MAX_NV], kind[MAX_NV], placed[MAX_NV];
  drm_tree t;
  size_t need, nwork;
  double *axis, *rot, *xyz, *mass, *com, *inertia, *q, *qd, *S, *B, *M, *h, *g, *M2, *h2, *g2, *work;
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
  free(axis), free(rot), free(xyz), free(mass), free(com), free(inertia), free(work);
  free(q), free(qd), free(S), free(B), free(M), free(h), free(g), free(M2), free(h2), free(g2);
  return 0;
}
