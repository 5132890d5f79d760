/* fuzz_measures.c: drm_dme_matrix, drm_rme_matrix, drm_drm_matrix (with and without the offset),
 * drm_ellipsoid_analyze, drm_ellipsoid_volume, drm_reach, drm_drmsi and drm_measure_adjoint, with their *_work
 * queries, under random dimensions, values, NULL pointers and short workspaces. The first byte
 * picks the function. */
#include "fuzz_common.h"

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
  size_t need = drm_dme_work(n, m), nwork = fz_nwork(f, need, &short_ws);
  double *M = inertia(f, n, &bad), *J = fz_doubles(f, fz_count2(m, n), &bad), *E = fz_out(fz_count2(m, n));
  double *w = fz_out(nwork);
  int dims_bad = !fz_dim_valid(n) || !fz_dim_valid(m);
  if ((need == 0) != dims_bad) FZ_FAIL("drm_dme_work(%d, %d) = %zu", n, m, need);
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
  size_t need = drm_rme_work(n, m, k), nwork = fz_nwork(f, need, &short_ws);
  double *Jj = fz_doubles(f, fz_count2(m, n), &bad), *Jn = fz_doubles(f, fz_count2(k, n), &bad);
  double *R = fz_out(fz_count2(m, n)), *w = fz_out(nwork);
  int dims_bad = !fz_dim_valid(n) || !fz_dim_valid(m) || !fz_dim_valid(k);
  if ((need == 0) != dims_bad) FZ_FAIL("drm_rme_work(%d, %d, %d) = %zu", n, m, k, need);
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
  size_t need = drm_drm_work(n, m, k), nwork = fz_nwork(f, need, &short_ws);
  size_t mm = fz_dim_valid(m) ? (size_t)m : 0, kk = fz_dim_valid(k) ? (size_t)k : 0;
  double *M = inertia(f, n, &bad), *Jj = fz_doubles(f, fz_count2(m, n), &bad);
  double *Jn = fz_doubles(f, fz_count2(k, n), &bad);
  double *aj = fz_doubles(f, mm, &bad_off), *an = fz_doubles(f, kk, &bad_off), *rnd = fz_doubles(f, kk, &bad_off);
  double *A = fz_out(fz_count2(m, n)), *o = fz_out(mm), *w = fz_out(nwork);
  int dims_bad = !fz_dim_valid(n) || !fz_dim_valid(m) || !fz_dim_valid(k);
  int null_extra = want_offset && (nulls == 7 || nulls == 8 || nulls == 9);
  if ((need == 0) != dims_bad) FZ_FAIL("drm_drm_work(%d, %d, %d) = %zu", n, m, k, need);
  st = drm_drm_matrix(n, m, k, nulls == 1 ? NULL : M, nulls == 2 ? NULL : Jj, nulls == 3 ? NULL : Jn,
                      nulls == 7 ? NULL : aj, nulls == 8 ? NULL : an, nulls == 9 ? NULL : rnd, rtol,
                      nulls == 4 ? NULL : A, want_offset ? o : NULL, nulls == 5 ? NULL : &rank,
                      nulls == 6 ? NULL : w, nwork);
  fz_expect_error("drm_drm_matrix", st,
                  dims_bad || bad || short_ws || rtol_bad(rtol) || (want_offset && bad_off) || null_extra ||
                      nulls == 1 || nulls == 2 || nulls == 3 || nulls == 4 || nulls == 6,
                  "bad input");
  if (st == DRM_OK) {
    fz_expect_finite("drm_drm_matrix", "A", fz_count2(m, n), A);
    if (want_offset) fz_expect_finite("drm_drm_matrix", "offset", mm, o);
    if (nulls != 5 && (rank < 0 || rank > (k < n ? k : n))) FZ_FAIL("drm_drm_matrix: rank %d", rank);
  }
  free(M), free(Jj), free(Jn), free(aj), free(an), free(rnd), free(A), free(o), free(w);
}

static void fuzz_adjoint(fz *f) {
  int n = fz_dim(f, 1, 8), m = fz_dim(f, 1, 6), k = fz_dim(f, 1, 6), bad = 0, short_ws = 0, st;
  int kind = (int)(fz_u8(f) % 5) - 1, nulls = fz_u8(f) & 0x1f, dims_bad, needs_m, needs_n;
  double rtol = fz_rtol(f);
  size_t need = drm_measure_adjoint_work(n, m, k), nwork = fz_nwork(f, need, &short_ws);
  double *M = inertia(f, n, &bad), *Jj = fz_doubles(f, fz_count2(m, n), &bad);
  int bad_n = 0;
  double *Jn = fz_doubles(f, fz_count2(k, n), &bad_n);
  double *Mb = fz_out(fz_count2(n, n)), *Jb = fz_out(fz_count2(m, n)), *Nb = fz_out(fz_count2(k, n)), *w = fz_out(nwork);
  drm_ellipsoid e;
  dims_bad = !fz_dim_valid(n) || !fz_dim_valid(m) || !fz_dim_valid(k);
  if ((need == 0) != dims_bad) FZ_FAIL("drm_measure_adjoint_work(%d, %d, %d) = %zu", n, m, k, need);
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
  need = drm_ellipsoid_work(m, n);
  nwork = fz_nwork(f, need, &short_ws);
  A = fz_doubles(f, fz_count2(m, n), &bad);
  s = fz_out((size_t)p);
  axes = fz_out(p ? (size_t)m * p : 0);
  w = fz_out(nwork);
  e.rank = -5;
  e.measure = e.volume = NAN;
  if ((need == 0) != (p == 0)) FZ_FAIL("drm_ellipsoid_work(%d, %d) = %zu", m, n, need);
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

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);
int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size) {
  fz f;
  f.p = data;
  f.n = size;
  switch (fz_u8(&f) % 8) {
  case 0: fuzz_dme(&f); break;
  case 1: fuzz_rme(&f); break;
  case 2: fuzz_drm(&f); break;
  case 3: fuzz_analyze(&f); break;
  case 4: fuzz_volume(&f); break;
  case 5: fuzz_reach(&f); break;
  case 6: fuzz_adjoint(&f); break;
  default: fuzz_drmsi(&f); break;
  }
  return 0;
}
