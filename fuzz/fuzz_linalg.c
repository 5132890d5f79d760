/* fuzz_linalg.c: drm_cholesky, drm_cholesky_solve, drm_svd, drm_pinv, drm_nullspace_projector
 * and drm_status_message under random dimensions, values, NULL pointers and short workspaces.
 * The first byte picks the function. */
#include "fuzz_common.h"
#include "linalg.h"

/* dimensions: small mostly; sometimes one side long (up to DRM_MAX_DIM) and the other tiny, so
 * the boundary is reached without an O(n^3) call per input */
static void dims(fz *f, int *m, int *n, int cap_big) {
  *m = fz_dim(f, 1, 7);
  *n = fz_dim(f, 1, 7);
  if (fz_chance(f, 12)) {
    int big = 8 + (int)(fz_u32(f) % (uint32_t)(cap_big - 7));
    if (fz_u8(f) & 1) {
      *m = big;
      *n = 1 + fz_u8(f) % 2;
    } else {
      *n = big;
      *m = 1 + fz_u8(f) % 2;
    }
  }
}

static void fuzz_cholesky(fz *f) {
  int n = fz_dim(f, 1, 8), nan_lower = 0, null_a = fz_chance(f, 6), null_l = fz_chance(f, 6);
  int alias = fz_chance(f, 64), i, j, st;
  size_t nn = fz_count2(n, n);
  double *A = fz_doubles(f, nn, NULL), *L = alias ? A : fz_out(nn), *A0 = fz_out(nn);
  if (fz_chance(f, 128)) /* symmetric positive definite often enough to pass */
    for (j = 0; j < n && nn; ++j)
      for (i = 0; i < n; ++i) {
        if (i < j) A[i + (size_t)j * n] = A[j + (size_t)i * n];
        if (i == j) A[i + (size_t)j * n] = fabs(A[i + (size_t)j * n]) + 8.0 * n;
      }
  for (j = 0; j < n && nn; ++j)
    for (i = j; i < n; ++i)
      if (!isfinite(A[i + (size_t)j * n])) nan_lower = 1;
  if (nn) memcpy(A0, A, nn * sizeof(double));
  st = drm_cholesky(n, null_a ? NULL : A, null_l ? NULL : L);
  fz_expect_error("drm_cholesky", st, !fz_dim_valid(n) || null_a || null_l || nan_lower, "n, NULL or NaN");
  if (st == DRM_OK) {
    double scale = 0.0, err = 0.0;
    fz_expect_finite("drm_cholesky", "L", nn, L);
    for (j = 0; j < n; ++j)
      for (i = j; i < n; ++i) scale = fmax(scale, fabs(A0[i + (size_t)j * n]));
    for (j = 0; j < n; ++j) {
      if (!(L[j + (size_t)j * n] > 0.0)) FZ_FAIL("drm_cholesky: L[%d][%d] = %g", j, j, L[j + (size_t)j * n]);
      for (i = 0; i < j; ++i)
        if (L[i + (size_t)j * n] != 0.0) FZ_FAIL("drm_cholesky: L not lower triangular");
      for (i = j; i < n; ++i) {
        double v = 0.0;
        int p;
        for (p = 0; p <= j; ++p) v += L[i + (size_t)p * n] / sqrt(scale) * (L[j + (size_t)p * n] / sqrt(scale));
        err = fmax(err, fabs(v - A0[i + (size_t)j * n] / scale));
      }
    }
    if (err > 1e-10 * n) FZ_FAIL("drm_cholesky: |L L^T - A| / |A| = %g", err);
  }
  free(A0);
  if (!alias) free(L);
  free(A);
}

static void fuzz_cholesky_solve(fz *f) {
  int n = fz_dim(f, 1, 8), nrhs = fz_dim(f, 1, 4), bad = 0, st;
  int null_l = fz_chance(f, 6), null_b = fz_chance(f, 6);
  size_t nn = fz_count2(n, n), nb = fz_count2(n, nrhs);
  double *L = fz_doubles(f, nn, NULL), *B = fz_doubles(f, nb, &bad);
  int i, j;
  /* only L's lower triangle is read; a NaN there or in B is a bad input */
  for (j = 0; j < n && nn; ++j)
    for (i = j; i < n; ++i)
      if (!isfinite(L[i + (size_t)j * n])) bad = 1;
  st = drm_cholesky_solve(n, null_l ? NULL : L, nrhs, null_b ? NULL : B);
  fz_expect_error("drm_cholesky_solve", st, !fz_dim_valid(n) || !fz_dim_valid(nrhs) || null_l || null_b || bad,
                  "n, nrhs, NULL or NaN");
  if (st == DRM_OK) fz_expect_finite("drm_cholesky_solve", "X", nb, B);
  free(L);
  free(B);
}

static void fuzz_svd(fz *f) {
  int m, n, p, bad = 0, short_ws = 0, st, nulls;
  size_t need, nwork;
  double *A, *U, *s, *V, *w;
  dims(f, &m, &n, DRM_MAX_DIM);
  nulls = fz_u8(f);
  p = (fz_dim_valid(m) && fz_dim_valid(n)) ? (m < n ? m : n) : 0;
  need = drm_svd_work_size(m, n);
  if ((need == 0) != (p == 0)) FZ_FAIL("drm_svd_work_size(%d, %d) = %zu", m, n, need);
  nwork = fz_nwork(f, need, &short_ws);
  A = fz_doubles(f, fz_count2(m, n), &bad);
  U = fz_out(p ? (size_t)m * p : 0);
  s = fz_out((size_t)p);
  V = fz_out(p ? (size_t)n * p : 0);
  w = fz_out(nwork);
  st = drm_svd(m, n, (nulls & 0x1f) == 1 ? NULL : A, (nulls & 0x1f) == 2 ? NULL : U, (nulls & 0x1f) == 3 ? NULL : s,
               (nulls & 0x1f) == 4 ? NULL : V, (nulls & 0x1f) == 5 ? NULL : w, nwork);
  fz_expect_error("drm_svd", st, p == 0 || bad || short_ws || ((nulls & 0x1f) >= 1 && (nulls & 0x1f) <= 5),
                  "dims, NaN, workspace or NULL");
  if (st == DRM_OK) {
    int i;
    fz_expect_finite("drm_svd", "U", (size_t)m * p, U);
    fz_expect_finite("drm_svd", "s", (size_t)p, s);
    fz_expect_finite("drm_svd", "V", (size_t)n * p, V);
    for (i = 0; i < p; ++i)
      if (s[i] < 0.0 || (i > 0 && s[i] > s[i - 1])) FZ_FAIL("drm_svd: s not descending and >= 0");
  }
  free(A), free(U), free(s), free(V), free(w);
}

static void fuzz_pinv(fz *f) {
  int m, n, p, bad = 0, short_ws = 0, st, nulls, rank = -5;
  size_t need, nwork;
  double rtol, *A, *X, *w;
  dims(f, &m, &n, DRM_MAX_DIM);
  nulls = fz_u8(f);
  rtol = fz_rtol(f);
  p = (fz_dim_valid(m) && fz_dim_valid(n)) ? (m < n ? m : n) : 0;
  need = drm_pinv_work_size(m, n);
  nwork = fz_nwork(f, need, &short_ws);
  A = fz_doubles(f, fz_count2(m, n), &bad);
  X = fz_out(fz_count2(n, m));
  w = fz_out(nwork);
  st = drm_pinv(m, n, (nulls & 0x1f) == 1 ? NULL : A, rtol, (nulls & 0x1f) == 2 ? NULL : X,
                (nulls & 0x1f) == 3 ? NULL : &rank, (nulls & 0x1f) == 4 ? NULL : w, nwork);
  fz_expect_error("drm_pinv", st,
                  p == 0 || bad || short_ws || (nulls & 0x1f) == 1 || (nulls & 0x1f) == 2 || (nulls & 0x1f) == 4 ||
                      !(isfinite(rtol) && rtol >= 0.0 && rtol < 1.0),
                  "dims, NaN, workspace, rtol or NULL");
  if (st == DRM_OK) {
    fz_expect_finite("drm_pinv", "Aplus", fz_count2(n, m), X);
    if ((nulls & 0x1f) != 3 && (rank < 0 || rank > p)) FZ_FAIL("drm_pinv: rank %d of p = %d", rank, p);
  }
  free(A), free(X), free(w);
}

static void fuzz_projector(fz *f) {
  int k, n, p, bad = 0, short_ws = 0, st, nulls, rank = -5;
  size_t need, nwork;
  double rtol, *B, *P, *w;
  dims(f, &k, &n, 256); /* P is n x n */
  nulls = fz_u8(f);
  rtol = fz_rtol(f);
  p = (fz_dim_valid(k) && fz_dim_valid(n)) ? (k < n ? k : n) : 0;
  need = drm_nullspace_projector_work_size(k, n);
  nwork = fz_nwork(f, need, &short_ws);
  B = fz_doubles(f, fz_count2(k, n), &bad);
  P = fz_out(fz_count2(n, n));
  w = fz_out(nwork);
  st = drm_nullspace_projector(k, n, (nulls & 0x1f) == 1 ? NULL : B, rtol, (nulls & 0x1f) == 2 ? NULL : P,
                               (nulls & 0x1f) == 3 ? NULL : &rank, (nulls & 0x1f) == 4 ? NULL : w, nwork);
  fz_expect_error("drm_nullspace_projector", st,
                  p == 0 || bad || short_ws || (nulls & 0x1f) == 1 || (nulls & 0x1f) == 2 || (nulls & 0x1f) == 4 ||
                      !(isfinite(rtol) && rtol >= 0.0 && rtol < 1.0),
                  "dims, NaN, workspace, rtol or NULL");
  if (st == DRM_OK) {
    fz_expect_finite("drm_nullspace_projector", "P", fz_count2(n, n), P);
    if ((nulls & 0x1f) != 3 && (rank < 0 || rank > p)) FZ_FAIL("drm_nullspace_projector: rank %d", rank);
  }
  free(B), free(P), free(w);
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);
int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size) {
  fz f;
  f.p = data;
  f.n = size;
  switch (fz_u8(&f) % 6) {
  case 0: fuzz_cholesky(&f); break;
  case 1: fuzz_cholesky_solve(&f); break;
  case 2: fuzz_svd(&f); break;
  case 3: fuzz_pinv(&f); break;
  case 4: fuzz_projector(&f); break;
  default: {
    int st = (int)fz_u32(&f);
    const char *msg = drm_status_message(st);
    if (msg == NULL || strlen(msg) == 0) FZ_FAIL("drm_status_message(%d) empty", st);
  }
  }
  return 0;
}
