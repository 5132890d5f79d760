/* linalg.c: small dense linear algebra, column-major, caller-owned memory. */
#include <float.h>
#include <math.h>
#include <stdint.h>
#include <string.h>

#include "linalg.h"
#include "internal.h"

const char *drm_status_message(int status) {
  static const char *const msg[] = {
      "ok",
      "a required pointer is NULL",
      "a dimension is out of range or inconsistent",
      "an input holds NaN or Inf",
      "a matrix that must be symmetric positive definite is not",
      "the workspace is too short",
      "a generated kernel returned nonzero",
      "an iteration did not converge",
      "an argument is outside its domain",
      "no such kernel or point in the model",
      "a result overflows the range of double",
      "a matrix that must be invertible is singular",
      "an output overlaps an input or another output",
      "a rank changes within rounding here: no gradient",
  };
  const int count = (int)(sizeof msg / sizeof msg[0]);
  /* compare before negating: -INT_MIN overflows */
  if (status > 0 || status <= -count) return "unknown status";
  return msg[-status];
}

int drm__dim_ok(int d) { return d >= 1 && d <= DRM_MAX_DIM; }

int drm__lu_solve(int n, double *A, double *x) {
  int i, j, k;
  double amax = 0.0;
  for (i = 0; i < n * n; ++i)
    if (fabs(A[i]) > amax) amax = fabs(A[i]);
  if (!(amax > 0.0)) return DRM_ERR_SINGULAR;
  for (k = 0; k < n; ++k) {
    int piv = k;
    for (i = k + 1; i < n; ++i)
      if (fabs(A[i + k * n]) > fabs(A[piv + k * n])) piv = i;
    if (!(fabs(A[piv + k * n]) > 1e-13 * amax)) return DRM_ERR_SINGULAR;
    if (piv != k) {
      double t;
      for (j = 0; j < n; ++j) t = A[k + j * n], A[k + j * n] = A[piv + j * n], A[piv + j * n] = t;
      t = x[k], x[k] = x[piv], x[piv] = t;
    }
    for (i = k + 1; i < n; ++i) {
      double f = A[i + k * n] / A[k + k * n];
      for (j = k + 1; j < n; ++j) A[i + j * n] -= f * A[k + j * n];
      x[i] -= f * x[k];
    }
  }
  for (i = n - 1; i >= 0; --i) {
    double s = x[i];
    for (j = i + 1; j < n; ++j) s -= A[i + j * n] * x[j];
    x[i] = s / A[i + i * n];
  }
  return DRM_OK;
}

/* the exact test, one entry at a time: the slow path of drm__all_finite */
static int all_finite_scan(size_t count, const double *x) {
  size_t i;
  for (i = 0; i < count; ++i)
    if (!(x[i] - x[i] == 0.0)) return 0;
  return 1;
}

int drm__all_finite(size_t count, const double *x) {
  /* a sum that meets an Inf or a NaN is Inf or NaN: so a finite plain sum proves every entry
   * finite, at one add per entry and no branch. Sixteen sums (eight SSE2 pairs, or four AVX
   * quads) so that the adds do not wait on each other: a kernel's outputs (the humanoid's 21
   * Jacobians are 2268 doubles) are checked at every call. A sum that overflows or meets a
   * non-finite entry is no proof either way; the exact scan then decides. Exact in IEEE
   * arithmetic: not for -ffast-math, which no build here uses. */
  double s0 = 0.0, s1 = 0.0, s2 = 0.0, s3 = 0.0, s4 = 0.0, s5 = 0.0, s6 = 0.0, s7 = 0.0;
  double s8 = 0.0, s9 = 0.0, s10 = 0.0, s11 = 0.0, s12 = 0.0, s13 = 0.0, s14 = 0.0, s15 = 0.0, t;
  size_t i = 0;
  for (; i + 16 <= count; i += 16) {
    s0 += x[i], s1 += x[i + 1], s2 += x[i + 2], s3 += x[i + 3];
    s4 += x[i + 4], s5 += x[i + 5], s6 += x[i + 6], s7 += x[i + 7];
    s8 += x[i + 8], s9 += x[i + 9], s10 += x[i + 10], s11 += x[i + 11];
    s12 += x[i + 12], s13 += x[i + 13], s14 += x[i + 14], s15 += x[i + 15];
  }
  for (; i < count; ++i) s0 += x[i];
  /* fewer than sixteen: only s0 took any (a kernel's q, the map's 4 x 2 solves) */
  if (count < 16) return s0 - s0 == 0.0 ? 1 : all_finite_scan(count, x);
  t = (((s0 + s8) + (s1 + s9)) + ((s2 + s10) + (s3 + s11))) + (((s4 + s12) + (s5 + s13)) + ((s6 + s14) + (s7 + s15)));
  if (t - t == 0.0) return 1;
  return all_finite_scan(count, x);
}

/* Euclidean norm without overflow or underflow of the squares */
double drm__norm2(int n, const double *x) {
  double amax = 0.0, acc = 0.0;
  int i;
  /* the plain sum of squares is exact enough wherever it neither underflows nor overflows */
  for (i = 0; i < n; ++i) acc += x[i] * x[i];
  if (acc > 1e-290 && acc < 1e290) return sqrt(acc);
  acc = 0.0;
  for (i = 0; i < n; ++i)
    if (fabs(x[i]) > amax) amax = fabs(x[i]);
  if (amax == 0.0 || !isfinite(amax)) return amax;
  for (i = 0; i < n; ++i) {
    double t = x[i] / amax;
    acc += t * t;
  }
  return amax * sqrt(acc);
}

int drm__rtol_ok(double rtol) { return isfinite(rtol) && rtol >= 0.0 && rtol < 1.0; }

int drm__overlap(const void *a, size_t na, const void *b, size_t nb) {
  /* compared as integers: relational operators on pointers into different objects are undefined */
  uintptr_t x = (uintptr_t)a, y = (uintptr_t)b;
  if (na == 0 || nb == 0) return 0;
  return x < y ? y - x < na : x - y < nb;
}

/* column j's rows i0 .. i0 + 3 of the factor (L, n x n, column-major), the pivot d known: each
 * subtracts L_ip L_jp in ascending p from A_ij, then is divided by d; four independent chains */
static void chol_rows4(int n, double *L, int j, int i0, double d) {
  double *lj = L + (size_t)j * n + i0;
  double a0 = lj[0], a1 = lj[1], a2 = lj[2], a3 = lj[3];
  int p;
  for (p = 0; p < j; ++p) {
    const double *lp = L + (size_t)p * n + i0;
    double l = L[j + (size_t)p * n];
    a0 -= lp[0] * l;
    a1 -= lp[1] * l;
    a2 -= lp[2] * l;
    a3 -= lp[3] * l;
  }
  lj[0] = a0 / d;
  lj[1] = a1 / d;
  lj[2] = a2 / d;
  lj[3] = a3 / d;
}

/* the same for eight rows i0 .. i0 + 7 */
static void chol_rows8(int n, double *L, int j, int i0, double d) {
  double *lj = L + (size_t)j * n + i0;
  double a0 = lj[0], a1 = lj[1], a2 = lj[2], a3 = lj[3], a4 = lj[4], a5 = lj[5], a6 = lj[6], a7 = lj[7];
  int p;
  for (p = 0; p < j; ++p) {
    const double *lp = L + (size_t)p * n + i0;
    double l = L[j + (size_t)p * n];
    a0 -= lp[0] * l;
    a1 -= lp[1] * l;
    a2 -= lp[2] * l;
    a3 -= lp[3] * l;
    a4 -= lp[4] * l;
    a5 -= lp[5] * l;
    a6 -= lp[6] * l;
    a7 -= lp[7] * l;
  }
  lj[0] = a0 / d;
  lj[1] = a1 / d;
  lj[2] = a2 / d;
  lj[3] = a3 / d;
  lj[4] = a4 / d;
  lj[5] = a5 / d;
  lj[6] = a6 / d;
  lj[7] = a7 / d;
}

int drm__cholesky(int n, const double *A, double *L) {
  int i, j, p;
  if (L != A) {
    for (j = 0; j < n; ++j)
      for (i = j; i < n; ++i) L[i + (size_t)j * n] = A[i + (size_t)j * n];
  }
  /* the textbook dot-product form, entry by entry the same operations in the same order (the
   * same doubles, bit for bit), but a column's rows go eight or four at a time: one row's
   * subtractions are a chain, and independent chains side by side keep the adder busy */
  for (j = 0; j < n; ++j) {
    double *lj = L + (size_t)j * n;
    double d = lj[j];
    /* the matrix is decided SPD on its own scale: a pivot must stay above eps times the diagonal */
    double ref = fabs(d);
    for (p = 0; p < j; ++p) d -= L[j + (size_t)p * n] * L[j + (size_t)p * n];
    if (!(d > 64.0 * DBL_EPSILON * ref) || !isfinite(d)) return DRM_ERR_NOT_SPD;
    d = sqrt(d);
    lj[j] = d;
    i = j + 1;
    for (; i + 8 <= n; i += 8) chol_rows8(n, L, j, i, d);
    for (; i + 4 <= n; i += 4) chol_rows4(n, L, j, i, d);
    for (; i < n; ++i) {
      double v = lj[i];
      for (p = 0; p < j; ++p) v -= L[i + (size_t)p * n] * L[j + (size_t)p * n];
      lj[i] = v / d;
    }
  }
  for (j = 1; j < n; ++j)
    for (i = 0; i < j; ++i) L[i + (size_t)j * n] = 0.0;
  return DRM_OK;
}

int drm_cholesky(int n, const double *A, double *L) {
  int i, j;
  if (A == NULL || L == NULL) return DRM_ERR_NULL;
  if (!drm__dim_ok(n)) return DRM_ERR_DIM;
  for (j = 0; j < n; ++j)
    for (i = j; i < n; ++i)
      if (!isfinite(A[i + (size_t)j * n])) return DRM_ERR_NONFINITE;
  return drm__cholesky(n, A, L);
}

#define RECIP_MAX_N 64

int drm__cholesky_solve(int n, const double *L, int nrhs, double *B) {
  int i, j, c, recip = n <= RECIP_MAX_N;
  /* one division per pivot for the whole solve, then products: a division costs several
   * multiplications' time, and the 4-link map solves four right-hand sides per posture. Only
   * for pivots in [2^-500, 2^500], where 1 / d and v / d cannot overflow apart */
  double inv[RECIP_MAX_N];
  for (i = 0; i < n && recip; ++i) {
    double d = L[i + (size_t)i * n];
    if (!(fabs(d) >= 0x1p-500 && fabs(d) <= 0x1p500)) recip = 0;
    else inv[i] = 1.0 / d;
  }
  for (c = 0; c < nrhs; ++c) {
    double *b = B + (size_t)c * n;
    for (i = 0; i < n; ++i) {
      double v = b[i];
      for (j = 0; j < i; ++j) v -= L[i + (size_t)j * n] * b[j];
      b[i] = recip ? v * inv[i] : v / L[i + (size_t)i * n];
    }
    for (i = n - 1; i >= 0; --i) {
      double v = b[i];
      for (j = i + 1; j < n; ++j) v -= L[j + (size_t)i * n] * b[j];
      b[i] = recip ? v * inv[i] : v / L[i + (size_t)i * n];
    }
  }
  if (!drm__all_finite((size_t)n * (size_t)nrhs, B)) return DRM_ERR_OVERFLOW;
  return DRM_OK;
}

int drm_cholesky_solve(int n, const double *L, int nrhs, double *B) {
  int i, j;
  if (L == NULL || B == NULL) return DRM_ERR_NULL;
  if (!drm__dim_ok(n) || !drm__dim_ok(nrhs)) return DRM_ERR_DIM;
  if (!drm__all_finite((size_t)n * (size_t)nrhs, B)) return DRM_ERR_NONFINITE;
  /* L is the caller's: a factor from drm_cholesky has a finite lower triangle and a positive
   * diagonal; anything else would divide by zero or spread NaN */
  for (j = 0; j < n; ++j) {
    for (i = j; i < n; ++i)
      if (!isfinite(L[i + (size_t)j * n])) return DRM_ERR_NONFINITE;
    if (!(L[j + (size_t)j * n] > 0.0)) return DRM_ERR_NOT_SPD;
  }
  return drm__cholesky_solve(n, L, nrhs, B);
}

/* one-sided Jacobi (Hestenes) on G (r x c): rotate column pairs until orthogonal, accumulating
 * the rotations in V (c x c) unless V is NULL. The columns' norms are then G's singular values. */
int drm__jacobi(int r, int c, double *G, double *V) {
  int sweep, p, q, i;
  /* orthogonality is declared at r eps (as LAPACK's dgesvj does with sqrt(r) eps): demanding
   * plain eps lets rounding keep rotating nearly orthogonal pairs forever */
  const double tol = (double)(r > 4 ? r : 4) * DBL_EPSILON;
  double amax = 0.0, scale = 1.0;
  int e2, st = DRM_ERR_NO_CONVERGENCE;
  size_t idx, count = (size_t)r * (size_t)c;
  /* scale by a power of two (exact) so that the squares below neither overflow nor underflow */
  for (idx = 0; idx < count; ++idx)
    if (fabs(G[idx]) > amax) amax = fabs(G[idx]);
  /* only far from 1 does the scaling matter; near it, skip the two passes */
  if (amax > 0.0 && (amax < 0x1p-400 || amax > 0x1p400)) {
    (void)frexp(amax, &e2);
    scale = ldexp(1.0, -e2);
    for (idx = 0; idx < count; ++idx) G[idx] *= scale;
  }
  if (V != NULL) {
    memset(V, 0, sizeof(double) * (size_t)c * (size_t)c);
    for (i = 0; i < c; ++i) V[i + (size_t)i * c] = 1.0;
  }
  for (sweep = 0; sweep < DRM__JACOBI_MAX_SWEEPS; ++sweep) {
    int rotated = 0;
    for (p = 0; p < c - 1; ++p) {
      for (q = p + 1; q < c; ++q) {
        double *gp = G + (size_t)p * r, *gq = G + (size_t)q * r;
        double alpha = 0.0, beta = 0.0, gamma = 0.0, zeta, t, cs, sn;
        for (i = 0; i < r; ++i) {
          alpha += gp[i] * gp[i];
          beta += gq[i] * gq[i];
          gamma += gp[i] * gq[i];
        }
        if (alpha == 0.0 || beta == 0.0) continue;
        if (fabs(gamma) <= tol * sqrt(alpha) * sqrt(beta)) continue;
        rotated = 1;
        zeta = (beta - alpha) / (2.0 * gamma);
        /* |t| <= 1; past 1e150, sqrt(1 + zeta^2) would overflow and t = 1 / (2 zeta) anyway */
        t = fabs(zeta) > 1e150 ? 0.5 / zeta : (zeta >= 0.0 ? 1.0 : -1.0) / (fabs(zeta) + sqrt(1.0 + zeta * zeta));
        cs = 1.0 / sqrt(1.0 + t * t);
        sn = cs * t;
        for (i = 0; i < r; ++i) {
          double a = gp[i], b = gq[i];
          gp[i] = cs * a - sn * b;
          gq[i] = sn * a + cs * b;
        }
        for (i = 0; V != NULL && i < c; ++i) {
          double *vp = V + (size_t)p * c, *vq = V + (size_t)q * c;
          double a = vp[i], b = vq[i];
          vp[i] = cs * a - sn * b;
          vq[i] = sn * a + cs * b;
        }
      }
    }
    if (!rotated) {
      st = DRM_OK;
      break;
    }
  }
  if (scale != 1.0)
    for (idx = 0; idx < count; ++idx) G[idx] /= scale;
  return st;
}

/* normalise G's columns into Q (r x c) with s their norms; columns whose norm is negligible are
 * replaced by unit vectors orthogonal to the others, so Q stays orthonormal */
static void normalise_columns(int r, int c, const double *G, double *Q, double *s) {
  int j, i, e, p, e0 = 0;
  double smax = 0.0, noise;
  for (j = 0; j < c; ++j) {
    s[j] = drm__norm2(r, G + (size_t)j * r);
    if (s[j] > smax) smax = s[j];
  }
  /* a column at the rounding level of the largest one has no direction of its own: the Jacobi
   * rotations cannot orthogonalise it (their own rounding is that big), so it is completed */
  noise = 4.0 * (double)(r > c ? r : c) * DBL_EPSILON * smax;
  for (j = 0; j < c; ++j) {
    if (s[j] > noise && s[j] > 1e4 * DBL_MIN) {
      for (i = 0; i < r; ++i) Q[i + (size_t)j * r] = G[i + (size_t)j * r] / s[j];
    } else {
      for (i = 0; i < r; ++i) Q[i + (size_t)j * r] = 0.0;
    }
  }
  /* orthonormal completion: Gram-Schmidt of unit vectors against the columns already set. The
   * candidates start after the last one used: starting at e_0 each time made a zero matrix
   * O(n^4) (fuzz_measures: a 294 x 294 B timed out; 1024 x 1024 took minutes) */
  for (j = 0; j < c; ++j) {
    double *qj = Q + (size_t)j * r;
    double nrm = 0.0;
    int t;
    for (i = 0; i < r; ++i) nrm += qj[i] * qj[i];
    if (nrm > 0.5) continue;
    for (t = 0; t < r; ++t) {
      double len = 0.0;
      e = (e0 + t) % r;
      for (i = 0; i < r; ++i) qj[i] = (i == e) ? 1.0 : 0.0;
      for (p = 0; p < c; ++p) {
        const double *qp = Q + (size_t)p * r;
        double d = 0.0, n2 = 0.0;
        if (p == j) continue;
        for (i = 0; i < r; ++i) n2 += qp[i] * qp[i];
        if (n2 < 0.5) continue;
        for (i = 0; i < r; ++i) d += qp[i] * qj[i];
        for (i = 0; i < r; ++i) qj[i] -= d * qp[i];
      }
      for (i = 0; i < r; ++i) len += qj[i] * qj[i];
      if (len > 0.25) {
        len = sqrt(len);
        for (i = 0; i < r; ++i) qj[i] /= len;
        e0 = e + 1;
        break;
      }
    }
  }
}

static void swap_cols(int r, double *X, int a, int b) {
  int i;
  for (i = 0; i < r; ++i) {
    double t = X[i + (size_t)a * r];
    X[i + (size_t)a * r] = X[i + (size_t)b * r];
    X[i + (size_t)b * r] = t;
  }
}

size_t drm_svd_work_size(int m, int n) {
  size_t lo = (size_t)(m < n ? m : n), hi = (size_t)(m < n ? n : m);
  if (!drm__dim_ok(m) || !drm__dim_ok(n)) return 0;
  return hi * lo + lo * lo;
}

int drm_svd(int m, int n, const double *A, double *U, double *s, double *V, double *work, size_t nwork) {
  int p, i, j, st, e = 0;
  size_t x;
  double *G, *W, amax = 0.0;
  if (A == NULL || U == NULL || s == NULL || V == NULL || work == NULL) return DRM_ERR_NULL;
  if (!drm__dim_ok(m) || !drm__dim_ok(n)) return DRM_ERR_DIM;
  if (nwork < drm_svd_work_size(m, n)) return DRM_ERR_WORKSPACE;
  if (!drm__all_finite((size_t)m * (size_t)n, A)) return DRM_ERR_NONFINITE;
  p = m < n ? m : n;
  G = work;
  W = work + (size_t)(m < n ? n : m) * (size_t)p;
  /* work on A / 2^e with its largest entry in [0.5, 1): the column sums of squares can then
   * neither overflow (entries near 1e308) nor underflow to zero (entries near 1e-200); dividing
   * by a power of two is exact */
  for (x = 0; x < (size_t)m * (size_t)n; ++x) amax = fmax(amax, fabs(A[x]));
  if (amax > 0.0) (void)frexp(amax, &e);
  if (m >= n) {
    /* A V = G, so A = (G / s) diag(s) V^T */
    for (x = 0; x < (size_t)m * (size_t)n; ++x) G[x] = ldexp(A[x], -e);
    st = drm__jacobi(m, n, G, W);
    if (st != DRM_OK) return st;
    normalise_columns(m, n, G, U, s);
    memcpy(V, W, sizeof(double) * (size_t)n * (size_t)n);
  } else {
    /* the same on A^T (n x m): A^T = Ug diag(s) W^T, so A = W diag(s) Ug^T */
    for (j = 0; j < n; ++j)
      for (i = 0; i < m; ++i) G[j + (size_t)i * n] = ldexp(A[i + (size_t)j * m], -e);
    st = drm__jacobi(n, m, G, W);
    if (st != DRM_OK) return st;
    normalise_columns(n, m, G, V, s);
    memcpy(U, W, sizeof(double) * (size_t)m * (size_t)m);
  }
  /* descending order */
  for (i = 0; i < p; ++i) {
    int best = i;
    for (j = i + 1; j < p; ++j)
      if (s[j] > s[best]) best = j;
    if (best != i) {
      double t = s[i];
      s[i] = s[best];
      s[best] = t;
      swap_cols(m, U, i, best);
      swap_cols(n, V, i, best);
    }
  }
  for (i = 0; i < p; ++i) s[i] = ldexp(s[i], e);
  if (!drm__all_finite((size_t)p, s)) return DRM_ERR_OVERFLOW;
  return DRM_OK;
}

/* the rank of a descending spectrum under a relative tolerance */
int drm__rank(int p, const double *s, double rtol) {
  int r = 0;
  if (p < 1 || !(s[0] > 0.0)) return 0;
  while (r < p && s[r] > rtol * s[0]) ++r;
  return r;
}

size_t drm_pinv_work_size(int m, int n) {
  size_t p = (size_t)(m < n ? m : n);
  if (!drm__dim_ok(m) || !drm__dim_ok(n)) return 0;
  return (size_t)m * p + p + (size_t)n * p + drm_svd_work_size(m, n);
}

int drm_pinv(int m, int n, const double *A, double rtol, double *Aplus, int *rank, double *work, size_t nwork) {
  int p, r, i, j, c, st;
  double *U, *s, *V;
  if (A == NULL || Aplus == NULL || work == NULL) return DRM_ERR_NULL;
  if (!drm__dim_ok(m) || !drm__dim_ok(n)) return DRM_ERR_DIM;
  if (!drm__rtol_ok(rtol)) return DRM_ERR_DOMAIN;
  if (nwork < drm_pinv_work_size(m, n)) return DRM_ERR_WORKSPACE;
  p = m < n ? m : n;
  U = work;
  s = U + (size_t)m * p;
  V = s + p;
  st = drm_svd(m, n, A, U, s, V, V + (size_t)n * p, nwork - ((size_t)m * p + p + (size_t)n * p));
  if (st != DRM_OK) return st;
  r = drm__rank(p, s, rtol);
  /* A+ = V_r diag(1/s_r) U_r^T */
  for (j = 0; j < m; ++j) {
    for (i = 0; i < n; ++i) {
      double v = 0.0;
      for (c = 0; c < r; ++c) v += V[i + (size_t)c * n] * U[j + (size_t)c * m] / s[c];
      Aplus[i + (size_t)j * n] = v;
    }
  }
  /* 1 / s overflows when a kept singular value is below about 1e-308 */
  if (!drm__all_finite((size_t)n * (size_t)m, Aplus)) return DRM_ERR_OVERFLOW;
  if (rank != NULL) *rank = r;
  return DRM_OK;
}

size_t drm_nullspace_projector_work_size(int k, int n) { return drm_pinv_work_size(k, n); }

int drm_nullspace_projector(int k, int n, const double *B, double rtol, double *P, int *rank, double *work,
                            size_t nwork) {
  int p, r, i, j, c, st;
  double *U, *s, *V;
  if (B == NULL || P == NULL || work == NULL) return DRM_ERR_NULL;
  if (!drm__dim_ok(k) || !drm__dim_ok(n)) return DRM_ERR_DIM;
  if (!drm__rtol_ok(rtol)) return DRM_ERR_DOMAIN;
  if (nwork < drm_nullspace_projector_work_size(k, n)) return DRM_ERR_WORKSPACE;
  p = k < n ? k : n;
  U = work;
  s = U + (size_t)k * p;
  V = s + p;
  st = drm_svd(k, n, B, U, s, V, V + (size_t)n * p, nwork - ((size_t)k * p + p + (size_t)n * p));
  if (st != DRM_OK) return st;
  r = drm__rank(p, s, rtol);
  /* B+ B = V_r V_r^T, the projector onto B's row space */
  for (j = 0; j < n; ++j) {
    for (i = 0; i < n; ++i) {
      double v = (i == j) ? 1.0 : 0.0;
      for (c = 0; c < r; ++c) v -= V[i + (size_t)c * n] * V[j + (size_t)c * n];
      P[i + (size_t)j * n] = v;
    }
  }
  if (rank != NULL) *rank = r;
  return DRM_OK;
}
