/* fuzz_measures.c: drm_dme_matrix, drm_rme_matrix, drm_drme_matrix (with and without the offset),
 * drm_ellipsoid_analyze, drm_ellipsoid_volume, drm_reach, drm_drmsi and drm_measure_adjoint, with
 * their *_work_size queries, and the batches (drm_*_batch: svd, pinv, nullspace_projector, ellipsoid,
 * dme, rme, drm), under random dimensions, values, NULL pointers and short workspaces; and the map's
 * per-configuration measures (internal: drm__map_point), whose fixed-size path must give the general
 * path's status and doubles bit for bit. The first byte picks the function. */
#include "fuzz_common.h"
#include "gradient.h"
#include "internal.h"
#include "linalg.h"
#include "measures.h"

/* an SPD-ish M often enough that the measures get past the Cholesky factorisation */
static double *inertia(fz *f, int n, int *bad) {
  size_t nn = fz_count2(n, n);
  double *M = fz_doubles(f, nn, NULL);
  int i, j;
  if (nn && fz_chance(f, 160)) {
    for (j = 0; j < n; ++j)
      for (i = 0; i < n; ++i) {
        if (i < j) M[i + (size_t)j * n] = M[j + (size_t)i * n];
        if (i == j && isfinite(M[i + (size_t)j * n])) M[i + (size_t)j * n] = fabs(M[i + (size_t)j * n]) + 4.0 * n;
      }
  }
  for (i = 0; i < (int)nn; ++i)
    if (!isfinite(M[i])) *bad = 1;
  return M;
}

static int rtol_bad(double rtol) { return !(isfinite(rtol) && rtol >= 0.0 && rtol < 1.0); }

static void fuzz_dme(fz *f) {
  int n = fz_dim(f, 1, 8), m = fz_dim(f, 1, 6), bad = 0, short_ws = 0, nulls = fz_u8(f) & 0x1f, st;
  size_t need = drm_dme_work_size(n, m), nwork = fz_nwork(f, need, &short_ws);
  double *M = inertia(f, n, &bad), *J = fz_doubles(f, fz_count2(m, n), &bad), *E = fz_out(fz_count2(m, n));
  double *w = fz_out(nwork);
  int dims_bad = !fz_dim_valid(n) || !fz_dim_valid(m);
  if ((need == 0) != dims_bad) FZ_FAIL("drm_dme_work_size(%d, %d) = %zu", n, m, need);
  st = drm_dme_matrix(n, m, nulls == 1 ? NULL : M, nulls == 2 ? NULL : J, nulls == 3 ? NULL : E,
                      nulls == 4 ? NULL : w, nwork);
  fz_expect_error("drm_dme_matrix", st, dims_bad || bad || short_ws || (nulls >= 1 && nulls <= 4), "bad input");
  if (st == DRM_OK) fz_expect_finite("drm_dme_matrix", "E", fz_count2(m, n), E);
  free(M), free(J), free(E), free(w);
}

static void fuzz_rme(fz *f) {
  int n = fz_dim(f, 1, 8), m = fz_dim(f, 1, 6), k = fz_dim(f, 1, 6), bad = 0, short_ws = 0, st, rank = -5;
  int nulls = fz_u8(f) & 0x1f;
  double rtol = fz_rtol(f);
  size_t need = drm_rme_work_size(n, m, k), nwork = fz_nwork(f, need, &short_ws);
  double *Jj = fz_doubles(f, fz_count2(m, n), &bad), *Jn = fz_doubles(f, fz_count2(k, n), &bad);
  double *R = fz_out(fz_count2(m, n)), *w = fz_out(nwork);
  int dims_bad = !fz_dim_valid(n) || !fz_dim_valid(m) || !fz_dim_valid(k);
  if ((need == 0) != dims_bad) FZ_FAIL("drm_rme_work_size(%d, %d, %d) = %zu", n, m, k, need);
  st = drm_rme_matrix(n, m, k, nulls == 1 ? NULL : Jj, nulls == 2 ? NULL : Jn, rtol, nulls == 3 ? NULL : R,
                      nulls == 4 ? NULL : &rank, nulls == 5 ? NULL : w, nwork);
  fz_expect_error("drm_rme_matrix", st,
                  dims_bad || bad || short_ws || rtol_bad(rtol) || nulls == 1 || nulls == 2 || nulls == 3 ||
                      nulls == 5,
                  "bad input");
  if (st == DRM_OK) {
    fz_expect_finite("drm_rme_matrix", "R", fz_count2(m, n), R);
    if (nulls != 4 && (rank < 0 || rank > (k < n ? k : n))) FZ_FAIL("drm_rme_matrix: rank %d", rank);
  }
  free(Jj), free(Jn), free(R), free(w);
}

static void fuzz_drm(fz *f) {
  int n = fz_dim(f, 1, 8), m = fz_dim(f, 1, 6), k = fz_dim(f, 1, 6), bad = 0, bad_off = 0, short_ws = 0, st;
  int rank = -5, nulls = fz_u8(f) & 0x1f, want_offset = fz_chance(f, 128);
  double rtol = fz_rtol(f);
  size_t need = drm_drme_work_size(n, m, k), nwork = fz_nwork(f, need, &short_ws);
  size_t mm = fz_dim_valid(m) ? (size_t)m : 0, kk = fz_dim_valid(k) ? (size_t)k : 0;
  double *M = inertia(f, n, &bad), *Jj = fz_doubles(f, fz_count2(m, n), &bad);
  double *Jn = fz_doubles(f, fz_count2(k, n), &bad);
  double *aj = fz_doubles(f, mm, &bad_off), *an = fz_doubles(f, kk, &bad_off), *rnd = fz_doubles(f, kk, &bad_off);
  double *A = fz_out(fz_count2(m, n)), *o = fz_out(mm), *w = fz_out(nwork);
  int dims_bad = !fz_dim_valid(n) || !fz_dim_valid(m) || !fz_dim_valid(k);
  int null_extra = want_offset && (nulls == 7 || nulls == 8 || nulls == 9);
  if ((need == 0) != dims_bad) FZ_FAIL("drm_drme_work_size(%d, %d, %d) = %zu", n, m, k, need);
  st = drm_drme_matrix(n, m, k, nulls == 1 ? NULL : M, nulls == 2 ? NULL : Jj, nulls == 3 ? NULL : Jn,
                      nulls == 7 ? NULL : aj, nulls == 8 ? NULL : an, nulls == 9 ? NULL : rnd, rtol,
                      nulls == 4 ? NULL : A, want_offset ? o : NULL, nulls == 5 ? NULL : &rank,
                      nulls == 6 ? NULL : w, nwork);
  fz_expect_error("drm_drme_matrix", st,
                  dims_bad || bad || short_ws || rtol_bad(rtol) || (want_offset && bad_off) || null_extra ||
                      nulls == 1 || nulls == 2 || nulls == 3 || nulls == 4 || nulls == 6,
                  "bad input");
  if (st == DRM_OK) {
    fz_expect_finite("drm_drme_matrix", "A", fz_count2(m, n), A);
    if (want_offset) fz_expect_finite("drm_drme_matrix", "offset", mm, o);
    if (nulls != 5 && (rank < 0 || rank > (k < n ? k : n))) FZ_FAIL("drm_drme_matrix: rank %d", rank);
  }
  free(M), free(Jj), free(Jn), free(aj), free(an), free(rnd), free(A), free(o), free(w);
}

static void fuzz_adjoint(fz *f) {
  int n = fz_dim(f, 1, 8), m = fz_dim(f, 1, 6), k = fz_dim(f, 1, 6), bad = 0, short_ws = 0, st;
  int kind = (int)(fz_u8(f) % 5) - 1, nulls = fz_u8(f) & 0x1f, dims_bad, needs_m, needs_n;
  double rtol = fz_rtol(f);
  size_t need = drm_measure_adjoint_work_size(n, m, k), nwork = fz_nwork(f, need, &short_ws);
  double *M = inertia(f, n, &bad), *Jj = fz_doubles(f, fz_count2(m, n), &bad);
  int bad_n = 0;
  double *Jn = fz_doubles(f, fz_count2(k, n), &bad_n);
  double *Mb = fz_out(fz_count2(n, n)), *Jb = fz_out(fz_count2(m, n)), *Nb = fz_out(fz_count2(k, n)), *w = fz_out(nwork);
  drm_ellipsoid e;
  dims_bad = !fz_dim_valid(n) || !fz_dim_valid(m) || !fz_dim_valid(k);
  if ((need == 0) != dims_bad) FZ_FAIL("drm_measure_adjoint_work_size(%d, %d, %d) = %zu", n, m, k, need);
  needs_m = kind != DRM_MEASURE_RMM;
  needs_n = kind != DRM_MEASURE_DMM;
  st = drm_measure_adjoint(kind, n, m, k, nulls == 1 ? NULL : M, nulls == 2 ? NULL : Jj, nulls == 3 ? NULL : Jn, rtol,
                           nulls == 4 ? NULL : Mb, nulls == 5 ? NULL : Jb, nulls == 6 ? NULL : Nb,
                           nulls == 7 ? NULL : &e, nulls == 8 ? NULL : w, nwork);
  fz_expect_error("drm_measure_adjoint", st,
                  dims_bad || (bad && needs_m) || (needs_n && bad_n) || short_ws || rtol_bad(rtol) || kind < 0 ||
                      kind > 2 || (nulls == 1 && needs_m) || nulls == 2 || (nulls == 3 && needs_n) || nulls == 8,
                  "bad input");
  if (st == DRM_OK) {
    if (nulls != 4) fz_expect_finite("drm_measure_adjoint", "Mbar", fz_count2(n, n), Mb);
    if (nulls != 5) fz_expect_finite("drm_measure_adjoint", "Jjbar", fz_count2(m, n), Jb);
    if (nulls != 6 && needs_n) fz_expect_finite("drm_measure_adjoint", "Jnbar", fz_count2(k, n), Nb);
    if (nulls != 7 && (e.rank < 0 || e.rank > (m < n ? m : n) || !(e.measure >= 0.0) || !isfinite(e.measure)))
      FZ_FAIL("drm_measure_adjoint: rank %d, measure %g", e.rank, e.measure);
  }
  free(M), free(Jj), free(Jn), free(Mb), free(Jb), free(Nb), free(w);
}

static void fuzz_analyze(fz *f) {
  int m = fz_dim(f, 1, 7), n = fz_dim(f, 1, 9), bad = 0, short_ws = 0, st, nulls, p;
  double rtol;
  size_t need, nwork;
  double *A, *s, *axes, *w;
  drm_ellipsoid e;
  if (fz_chance(f, 8)) n = 100 + (int)(fz_u32(f) % (uint32_t)(DRM_MAX_DIM - 99)), m = 1 + fz_u8(f) % 2;
  nulls = fz_u8(f) & 0x1f;
  rtol = fz_rtol(f);
  p = (fz_dim_valid(m) && fz_dim_valid(n)) ? (m < n ? m : n) : 0;
  need = drm_ellipsoid_work_size(m, n);
  nwork = fz_nwork(f, need, &short_ws);
  A = fz_doubles(f, fz_count2(m, n), &bad);
  s = fz_out((size_t)p);
  axes = fz_out(p ? (size_t)m * p : 0);
  w = fz_out(nwork);
  e.rank = -5;
  e.measure = e.volume = NAN;
  if ((need == 0) != (p == 0)) FZ_FAIL("drm_ellipsoid_work_size(%d, %d) = %zu", m, n, need);
  st = drm_ellipsoid_analyze(m, n, nulls == 1 ? NULL : A, rtol, nulls == 2 ? NULL : s, nulls == 3 ? NULL : axes,
                             nulls == 4 ? NULL : &e, nulls == 5 ? NULL : w, nwork);
  fz_expect_error("drm_ellipsoid_analyze", st,
                  p == 0 || bad || short_ws || rtol_bad(rtol) || nulls == 1 || nulls == 2 || nulls == 5, "bad input");
  if (st == DRM_OK) {
    fz_expect_finite("drm_ellipsoid_analyze", "s", (size_t)p, s);
    if (nulls != 3) fz_expect_finite("drm_ellipsoid_analyze", "axes", (size_t)m * p, axes);
    if (nulls != 4) {
      if (e.rank < 0 || e.rank > p) FZ_FAIL("drm_ellipsoid_analyze: rank %d", e.rank);
      fz_expect_finite("drm_ellipsoid_analyze", "measure", 1, &e.measure);
      fz_expect_finite("drm_ellipsoid_analyze", "volume", 1, &e.volume);
      if (e.measure < 0.0 || e.volume < 0.0) FZ_FAIL("drm_ellipsoid_analyze: negative measure or volume");
    }
  }
  free(A), free(s), free(axes), free(w);
}

static void fuzz_volume(fz *f) {
  int r = fz_dim(f, 0, 8), bad = 0, neg = 0, st, i, null_s = fz_chance(f, 6), null_v = fz_chance(f, 6);
  size_t count = (r >= 0 && r <= DRM_MAX_DIM) ? (size_t)r : 0;
  double *s = fz_doubles(f, count, &bad), v = NAN;
  for (i = 0; i < (int)count; ++i)
    if (s[i] < 0.0) neg = 1;
  st = drm_ellipsoid_volume(r, (null_s || count == 0) ? NULL : s, null_v ? NULL : &v);
  fz_expect_error("drm_ellipsoid_volume", st,
                  r < 0 || r > DRM_MAX_DIM || null_v || (null_s && r > 0) || bad || neg, "bad input");
  if (st == DRM_OK) {
    fz_expect_finite("drm_ellipsoid_volume", "volume", 1, &v);
    if (v < 0.0) FZ_FAIL("drm_ellipsoid_volume: %g", v);
  }
  free(s);
}

static void fuzz_reach(fz *f) {
  int m = fz_dim(f, 1, 6), n = fz_dim(f, 1, 8), bad = 0, st, nulls = fz_u8(f) & 0x1f, i;
  size_t mm = fz_dim_valid(m) ? (size_t)m : 0;
  double *A = fz_doubles(f, fz_count2(m, n), &bad), *d = fz_doubles(f, mm, &bad), r = NAN, nd = 0.0;
  if (mm && !bad && fz_chance(f, 200)) { /* a unit direction most of the time */
    for (i = 0; i < m; ++i) nd += d[i] * d[i];
    nd = sqrt(nd);
    if (nd > 0.0 && isfinite(nd))
      for (i = 0; i < m; ++i) d[i] /= nd;
  }
  st = drm_reach(m, n, nulls == 1 ? NULL : A, nulls == 2 ? NULL : d, nulls == 3 ? NULL : &r);
  fz_expect_error("drm_reach", st, !fz_dim_valid(m) || !fz_dim_valid(n) || bad || (nulls >= 1 && nulls <= 3),
                  "bad input");
  if (st == DRM_OK) fz_expect_finite("drm_reach", "reach", 1, &r);
  free(A), free(d);
}

static void fuzz_drmsi(fz *f) {
  int count = fz_dim(f, 1, 8), bad = 0, st, nulls = fz_u8(f) & 0x1f;
  size_t c = fz_dim_valid(count) ? (size_t)count : 0;
  double *a = fz_doubles(f, c, &bad), *v = fz_doubles(f, c, &bad), out = NAN;
  st = drm_drmsi(count, nulls == 1 ? NULL : a, nulls == 2 ? NULL : v, nulls == 3 ? NULL : &out);
  fz_expect_error("drm_drmsi", st, c == 0 || bad || (nulls >= 1 && nulls <= 3), "bad input");
  if (st == DRM_OK) fz_expect_finite("drm_drmsi", "out", 1, &out);
  free(a), free(v);
}


/* the batches (status.h, "batches"): one of the seven, count -1..3 problems of random dimensions */
static void fuzz_batch(fz *f) {
  int op = fz_u8(f) % 7, n = fz_dim(f, 1, 7), m = fz_dim(f, 1, 5), k = fz_dim(f, 1, 5);
  int count = (int)(fz_u8(f) % 5) - 1, bad = 0, bad_off = 0, short_ws = 0, nulls = fz_u8(f) & 0x1f, st, c;
  int failed = -7, want_offset = fz_chance(f, 96), overlap = fz_chance(f, 12), p, dims_bad, must, i;
  double rtol = fz_rtol(f);
  size_t cnt = count > 0 ? (size_t)count : 0, nn = fz_count2(n, n), mn = fz_count2(m, n), kn = fz_count2(k, n);
  size_t mm = fz_dim_valid(m) ? (size_t)m : 0, kk = fz_dim_valid(k) ? (size_t)k : 0, need = 0, nwork, pp;
  double *M, *Jj, *Jn, *aj, *an, *rnd, *X, *off, *s, *axes, *V, *w;
  int *rank;
  drm_ellipsoid *e;
  dims_bad = !fz_dim_valid(n) || !fz_dim_valid(m) || (op >= 5 && !fz_dim_valid(k));
  p = dims_bad ? 0 : (m < n ? m : n);
  pp = (size_t)p;
  /* per problem: M (n x n) SPD-ish, Jj (m x n), Jn (k x n); a batch of them */
  M = fz_out(cnt * nn);
  for (c = 0; c < (int)cnt; ++c) {
    double *Mi = inertia(f, n, op == 4 || op == 6 ? &bad : &bad_off);
    memcpy(M + c * nn, Mi, nn * sizeof(double));
    free(Mi);
  }
  Jj = fz_doubles(f, cnt * mn, &bad);
  Jn = fz_doubles(f, cnt * kn, op >= 5 ? &bad : NULL);
  bad_off = 0;
  aj = fz_doubles(f, cnt * mm, &bad_off), an = fz_doubles(f, cnt * kk, &bad_off), rnd = fz_doubles(f, cnt * kk, &bad_off);
  X = fz_out(cnt * (nn > mn ? nn : mn)), off = fz_out(cnt * mm), s = fz_out(cnt * pp), axes = fz_out(cnt * mm * pp);
  V = fz_out(cnt * (size_t)(fz_dim_valid(n) ? n : 0) * pp);
  rank = (int *)malloc(cnt ? cnt * sizeof(int) : 1);
  e = (drm_ellipsoid *)malloc(cnt ? cnt * sizeof(drm_ellipsoid) : 1);
  if (rank == NULL || e == NULL) abort();
  for (i = 0; i < (int)cnt; ++i) rank[i] = 0;
  switch (op) {
  case 0: need = drm_svd_batch_work_size(m, n); break;
  case 1: need = drm_pinv_batch_work_size(m, n); break;
  case 2: need = drm_nullspace_projector_batch_work_size(m, n); break;
  case 3: need = drm_ellipsoid_batch_work_size(m, n); break;
  case 4: need = drm_dme_batch_work_size(n, m); break;
  case 5: need = drm_rme_batch_work_size(n, m, k); break;
  default: need = drm_drme_batch_work_size(n, m, k); break;
  }
  if ((need == 0) != (dims_bad != 0)) FZ_FAIL("batch %d: work(%d, %d, %d) = %zu", op, n, m, k, need);
  nwork = fz_nwork(f, need, &short_ws);
  w = fz_out(nwork);
  /* an output placed over the first input */
  overlap = overlap && cnt > 0 && mn > 0 && op != 3;
  if (overlap) {
    free(X);
    X = Jj; /* the matrix output's first block is Jj's */
  }
  must = dims_bad || count < 0 || short_ws || nulls == 1 || nulls == 3 || (nulls == 2 && op != 3) ||
         (bad && cnt > 0) || overlap;
  if (op != 0 && rtol_bad(rtol)) must = 1;
  {
    const double *A1 = nulls == 1 ? NULL : (op == 4 || op == 6 ? M : Jj);
    double *W = nulls == 3 ? NULL : w, *O = nulls == 2 ? NULL : X;
    switch (op) {
    case 0: st = drm_svd_batch(m, n, count, A1, O, s, V, &failed, W, nwork); break;
    case 1: st = drm_pinv_batch(m, n, count, A1, rtol, O, nulls == 4 ? NULL : rank, &failed, W, nwork); break;
    case 2: st = drm_nullspace_projector_batch(m, n, count, A1, rtol, O, rank, &failed, W, nwork); break;
    case 3:
      st = drm_ellipsoid_batch(m, n, count, A1, rtol, s, nulls == 4 ? NULL : axes, nulls == 5 ? NULL : e, &failed, W,
                               nwork);
      break;
    case 4:
      st = drm_dme_batch(n, m, count, A1, nulls == 6 ? NULL : Jj, rtol, O, s, axes, e, &failed, W, nwork);
      must |= nulls == 6;
      break;
    case 5:
      st = drm_rme_batch(n, m, k, count, A1, nulls == 6 ? NULL : Jn, rtol, O, rank, s, axes, e, &failed, W, nwork);
      must |= nulls == 6;
      break;
    default:
      st = drm_drme_batch(n, m, k, count, A1, nulls == 6 ? NULL : Jj, Jn, aj, an, nulls == 7 ? NULL : rnd, rtol, O,
                         want_offset ? off : NULL, rank, s, axes, e, &failed, W, nwork);
      must |= nulls == 6 || (want_offset && (nulls == 7 || (bad_off && cnt > 0)));
      break;
    }
  }
  fz_expect_error("batch", st, must, "bad input");
  if (failed < -1 || failed >= (count > 0 ? count : 1) || (st == DRM_OK && failed != -1))
    FZ_FAIL("batch %d: failed_at %d of %d", op, failed, count);
  if (st == DRM_OK && !overlap) {
    fz_expect_finite("batch", "s", op == 1 || op == 2 ? 0 : cnt * pp, s);
    for (i = 0; i < (int)cnt && (op == 2 || op == 5 || op == 6 || (op == 1 && nulls != 4)); ++i)
      if (rank[i] < 0 || rank[i] > (op == 1 ? p : op == 2 ? (m < n ? m : n) : (k < n ? k : n)))
        FZ_FAIL("batch %d: rank %d", op, rank[i]);
  }
  if (!overlap) free(X);
  free(M), free(Jj), free(Jn), free(aj), free(an), free(rnd), free(off), free(s), free(axes), free(V), free(w);
  free(rank), free(e);
}

/* the problem in the pairs the map's loop runs (drm__map_pair_fixed: packed where both halves
 * are regular, else scalar): beside itself, and before and after a regular partner (an arm
 * posture's M and rows); each half must give what the general path gives for it alone */
static void map_pairs(const double *M, const double *Jj, const double *Jn, double rtol, const double *want,
                      const int *want_rank, int want_st) {
  static const double M2[16] = {2.5, 0.75, 0.25, 0.0625, 0.75, 1.5, 0.5, 0.125, 0.25, 0.5, 1.0, 0.25,
                                0.0625, 0.125, 0.25, 0.5};
  static const double Jj2[8] = {-0.3, -0.1, 0.2, 0.05, 0.6, 0.4, 0.1, -0.2};
  static const double Jn2[8] = {-0.5, -0.4, -0.2, -0.1, 0.9, 0.6, 0.4, 0.2};
  double out2[6], w[64], rmm[2], drmm[2], svr[4], svd[4];
  int rank2[2], st2, order, l, rr[2], rd[2], st[2];
  for (l = 0; l < 6; ++l) out2[l] = NAN;
  rank2[0] = rank2[1] = -7;
  st2 = drm__map_point(4, 2, 2, M2, Jj2, Jn2, rtol, 1, &out2[0], &rank2[0], &out2[1], &out2[3], &rank2[1], &out2[4], w);
  for (order = 0; order < 3; ++order) {
    const double *Ms[2], *Js[2], *Ns[2];
    for (l = 0; l < 2; ++l) {
      int mine = order == 0 || (order == 1) == (l == 0);
      Ms[l] = mine ? M : M2, Js[l] = mine ? Jj : Jj2, Ns[l] = mine ? Jn : Jn2;
      rmm[l] = drmm[l] = svr[2 * l] = svr[2 * l + 1] = svd[2 * l] = svd[2 * l + 1] = NAN;
      rr[l] = rd[l] = -7;
    }
    (void)drm__map_pair_fixed(Ms, Js, Ns, rtol, rmm, rr, svr, drmm, rd, svd, st);
    for (l = 0; l < 2; ++l) {
      int mine = order == 0 || (order == 1) == (l == 0);
      const double *o = mine ? want : out2;
      const int *r = mine ? want_rank : rank2;
      double got[6];
      got[0] = rmm[l], got[1] = svr[2 * l], got[2] = svr[2 * l + 1], got[3] = drmm[l], got[4] = svd[2 * l];
      got[5] = svd[2 * l + 1];
      if (st[l] != (mine ? want_st : st2) || memcmp(got, o, sizeof got) != 0 || rr[l] != r[0] || rd[l] != r[1])
        FZ_FAIL("drm__map_pair_fixed (order %d) half %d: st %d rmm %.17g drmm %.17g, general st %d rmm %.17g drmm %.17g",
                order, l, st[l], got[0], got[3], mine ? want_st : st2, o[0], o[3]);
    }
  }
}

/* drm__map_point (the map's measures at one configuration: finite M, Jj^T, Jn^T and a good rtol,
 * as the map feeds it) on the fixed path's shape, fixed path against general path: the same
 * status, and every output byte the same (outputs poisoned with NaN first) */
static void fuzz_map_point(fz *f) {
  int bad = 0, g, i, st[2], rank[2][2];
  double *M = inertia(f, 4, &bad), *Jj = fz_doubles(f, 8, NULL), *Jn = fz_doubles(f, 8, NULL), rtol = fz_rtol(f);
  double out[2][6], w[64];
  /* the map's inputs are finite: a NaN or Inf read becomes a finite value */
  for (i = 0; i < 16; ++i)
    if (!isfinite(M[i])) M[i] = i % 5 == 0 ? 16.0 : 0.25;
  for (i = 0; i < 8; ++i) {
    if (!isfinite(Jj[i])) Jj[i] = -1.5;
    if (!isfinite(Jn[i])) Jn[i] = 0.75;
  }
  if (rtol_bad(rtol)) rtol = 1e-9;
  if (fz_chance(f, 64)) /* a hand task of rank one, or a measured row in the hand's span */
    for (i = 0; i < 4; ++i) (fz_chance(f, 128) ? Jn : Jj)[4 + i] = Jn[i] * 0.5;
  if (drm__map_point_work_size(4, 2, 2) <= 64) {
    for (g = 0; g < 2; ++g) {
      for (i = 0; i < 6; ++i) out[g][i] = NAN;
      rank[g][0] = rank[g][1] = -7;
      st[g] = drm__map_point(4, 2, 2, M, Jj, Jn, rtol, g, &out[g][0], &rank[g][0], &out[g][1], &out[g][3],
                             &rank[g][1], &out[g][4], w);
      fz_status_known("drm__map_point", st[g]);
    }
    if (st[0] != st[1] || memcmp(out[0], out[1], sizeof out[0]) != 0 || memcmp(rank[0], rank[1], sizeof rank[0]) != 0)
      FZ_FAIL("drm__map_point: fixed path st %d rmm %.17g drmm %.17g, general st %d rmm %.17g drmm %.17g", st[0],
              out[0][0], out[0][3], st[1], out[1][0], out[1][3]);
    map_pairs(M, Jj, Jn, rtol, out[1], rank[1], st[1]);
  }
  free(M), free(Jj), free(Jn);
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);
int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size) {
  fz f;
  uint8_t pick;
  f.p = data;
  f.n = size;
  /* 255 (added last, so that the committed seeds keep their meaning but two): drm__map_point */
  pick = fz_u8(&f);
  if (pick == 255) {
    fuzz_map_point(&f);
    return 0;
  }
  switch (pick % 9) {
  case 0: fuzz_dme(&f); break;
  case 1: fuzz_rme(&f); break;
  case 2: fuzz_drm(&f); break;
  case 3: fuzz_analyze(&f); break;
  case 4: fuzz_volume(&f); break;
  case 5: fuzz_reach(&f); break;
  case 6: fuzz_adjoint(&f); break;
  case 7: fuzz_batch(&f); break;
  default: fuzz_drmsi(&f); break;
  }
  return 0;
}
