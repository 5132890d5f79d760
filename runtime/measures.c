/* measures.c: the matrices of the DME, RME and DRM, their ellipsoids, and maps over many
 * configurations. Notation as in status.h and the paper's eqs. (8)-(24). */
#include <float.h>
#include <math.h>
#include <string.h>

#include "linalg.h"
#include "map.h"
#include "measures.h"
#include "internal.h"

#define M_PI_VALUE 3.14159265358979323846


/* X (n x m) = M^-1 J^T given M's Cholesky factor L; J: (m x n) */
static int solve_transposed(int n, int m, const double *L, const double *J, double *X) {
  int i, j;
  for (j = 0; j < m; ++j)
    for (i = 0; i < n; ++i) X[i + (size_t)j * n] = J[j + (size_t)i * m];
  return drm_cholesky_solve(n, L, m, X);
}

/* C (r x c) = A (r x s) B (s x c) */
static void matmul(int r, int s, int c, const double *A, const double *B, double *C) {
  int i, j, p;
  for (j = 0; j < c; ++j)
    for (i = 0; i < r; ++i) {
      double v = 0.0;
      for (p = 0; p < s; ++p) v += A[i + (size_t)p * r] * B[p + (size_t)j * s];
      C[i + (size_t)j * r] = v;
    }
}

/* C (r x c) = X^T (X: c x r) */
static void transpose(int c, int r, const double *X, double *C) {
  int i, j;
  for (j = 0; j < c; ++j)
    for (i = 0; i < r; ++i) C[i + (size_t)j * r] = X[j + (size_t)i * c];
}

size_t drm_dme_work_size(int n, int m) {
  if (!drm__dim_ok(n) || !drm__dim_ok(m)) return 0;
  return (size_t)n * n + (size_t)n * m;
}

int drm_dme_matrix(int n, int m, const double *M, const double *Jj, double *E, double *work, size_t nwork) {
  double *L, *X;
  int st;
  if (M == NULL || Jj == NULL || E == NULL || work == NULL) return DRM_ERR_NULL;
  if (!drm__dim_ok(n) || !drm__dim_ok(m)) return DRM_ERR_DIM;
  if (nwork < drm_dme_work_size(n, m)) return DRM_ERR_WORKSPACE;
  if (!drm__all_finite((size_t)n * n, M) || !drm__all_finite((size_t)m * n, Jj)) return DRM_ERR_NONFINITE;
  L = work;
  X = L + (size_t)n * n;
  if ((st = drm_cholesky(n, M, L)) != DRM_OK) return st;
  if ((st = solve_transposed(n, m, L, Jj, X)) != DRM_OK) return st;
  transpose(n, m, X, E);
  if (!drm__all_finite((size_t)m * n, E)) return DRM_ERR_OVERFLOW;
  return DRM_OK;
}

/* T (n x m) = X - Q Q^T X, where Q is an orthonormal basis of the numerical column space of
 * Y (n x k): the measured task's transposed matrix with the hand task's directions projected out.
 * Y is destroyed (orthogonalised in place, its kept columns normalised into Q). rank: out. */
static int project_out(int n, int m, int k, double *Y, const double *X, double rtol, double *T, int *rank) {
  int i, j, c, r = 0, st;
  double smax = 0.0;
  if ((st = drm__jacobi(n, k, Y, NULL)) != DRM_OK) return st;
  for (c = 0; c < k; ++c) {
    double nrm = drm__norm2(n, Y + (size_t)c * n);
    if (nrm > smax) smax = nrm;
  }
  /* keep the columns above the tolerance, normalised, packed to the front. The sweeps leave
   * columns too small to square unrotated (fuzz_measures: Jn^T = (1, 1e-300) kept both, rank 2
   * in R^1, R = -Jj): so take each column's part orthogonal to the kept ones, and at most n */
  for (c = 0; c < k && r < n; ++c) {
    double *y = Y + (size_t)c * n, nrm;
    int p;
    for (p = 0; p < r; ++p) {
      const double *qp = Y + (size_t)p * n;
      double d = 0.0;
      for (i = 0; i < n; ++i) d += qp[i] * y[i];
      for (i = 0; i < n; ++i) y[i] -= d * qp[i];
    }
    nrm = drm__norm2(n, y);
    if (nrm > 0.0 && nrm > rtol * smax) {
      for (i = 0; i < n; ++i) Y[i + (size_t)r * n] = Y[i + (size_t)c * n] / nrm;
      ++r;
    }
  }
  memcpy(T, X, sizeof(double) * (size_t)n * m);
  for (j = 0; j < m; ++j) {
    double *t = T + (size_t)j * n;
    const double *x = X + (size_t)j * n;
    for (c = 0; c < r; ++c) {
      const double *qc = Y + (size_t)c * n;
      double d = 0.0;
      for (i = 0; i < n; ++i) d += qc[i] * x[i];
      for (i = 0; i < n; ++i) t[i] -= d * qc[i];
    }
  }
  if (rank != NULL) *rank = r;
  return DRM_OK;
}

/* the rounding level of X - Q Q^T X for an (n x m) X: directions of the result below it are noise
 * of the projection, not motion (at a singular posture the true matrix can be exactly zero) */
static double noise_floor(int n, int m, const double *X) {
  return (double)(n + m) * DBL_EPSILON * drm__norm2(n * m, X);
}

static size_t denoise_work(int n, int m) {
  size_t p = (size_t)(m < n ? m : n);
  return (size_t)n * p + p + (size_t)m * p + drm_svd_work_size(n, m);
}

/* drop T's (n x m) singular directions at or below floor: T = sum over s_i > floor of s_i u_i v_i^T */
static int denoise(int n, int m, double *T, double floor, double *work, size_t nwork) {
  int p = m < n ? m : n, i, j, c, st, noisy = 0;
  double *U = work, *sv = U + (size_t)n * p, *V = sv + p;
  if (!(floor > 0.0)) return DRM_OK;
  st = drm_svd(n, m, T, U, sv, V, V + (size_t)m * p, nwork - ((size_t)n * p + p + (size_t)m * p));
  if (st != DRM_OK) return st;
  for (c = 0; c < p; ++c)
    if (sv[c] > 0.0 && sv[c] <= floor) noisy = 1;
  if (!noisy) return DRM_OK;
  for (j = 0; j < m; ++j)
    for (i = 0; i < n; ++i) {
      double v = 0.0;
      for (c = 0; c < p && sv[c] > floor; ++c) v += U[i + (size_t)c * n] * sv[c] * V[j + (size_t)c * m];
      T[i + (size_t)j * n] = v;
    }
  return DRM_OK;
}

/* singular values of T (n x m) into s (p = min(n, m)), descending; G (n x m) is scratch */
static int singular_values(int n, int m, const double *T, double *s, double *G) {
  int i, j, p = m < n ? m : n, st;
  memcpy(G, T, sizeof(double) * (size_t)n * m);
  if ((st = drm__jacobi(n, m, G, NULL)) != DRM_OK) return st;
  /* column norms, then a partial selection sort for the p largest */
  for (j = 0; j < m; ++j) G[(size_t)j * n] = drm__norm2(n, G + (size_t)j * n);
  for (i = 0; i < p; ++i) {
    int best = i;
    double t;
    for (j = i + 1; j < m; ++j)
      if (G[(size_t)j * n] > G[(size_t)best * n]) best = j;
    t = G[(size_t)i * n];
    G[(size_t)i * n] = G[(size_t)best * n];
    G[(size_t)best * n] = t;
    s[i] = G[(size_t)i * n];
  }
  return DRM_OK;
}

size_t drm_rme_work_size(int n, int m, int k) {
  if (!drm__dim_ok(n) || !drm__dim_ok(m) || !drm__dim_ok(k)) return 0;
  return (size_t)n * k + 2 * (size_t)n * m + denoise_work(n, m);
}

int drm_rme_matrix(int n, int m, int k, const double *Jj, const double *Jn, double rtol, double *R, int *rank_n,
                   double *work, size_t nwork) {
  double *Y, *X, *T;
  int st;
  if (Jj == NULL || Jn == NULL || R == NULL || work == NULL) return DRM_ERR_NULL;
  if (!drm__dim_ok(n) || !drm__dim_ok(m) || !drm__dim_ok(k)) return DRM_ERR_DIM;
  if (!drm__rtol_ok(rtol)) return DRM_ERR_DOMAIN;
  if (nwork < drm_rme_work_size(n, m, k)) return DRM_ERR_WORKSPACE;
  if (!drm__all_finite((size_t)m * n, Jj) || !drm__all_finite((size_t)k * n, Jn)) return DRM_ERR_NONFINITE;
  Y = work;
  X = Y + (size_t)n * k;
  T = X + (size_t)n * m;
  /* R^T = Jj^T - W W^T Jj^T, W an orthonormal basis of Jn's row space: R = Jj (I - Jn+ Jn) */
  transpose(k, n, Jn, Y);
  transpose(m, n, Jj, X);
  if ((st = project_out(n, m, k, Y, X, rtol, T, rank_n)) != DRM_OK) return st;
  st = denoise(n, m, T, noise_floor(n, m, X), T + (size_t)n * m, nwork - (k + 2 * (size_t)m) * (size_t)n);
  if (st != DRM_OK) return st;
  transpose(n, m, T, R);
  if (!drm__all_finite((size_t)m * n, R)) return DRM_ERR_OVERFLOW;
  return DRM_OK;
}

size_t drm_drme_work_size(int n, int m, int k) {
  size_t nn;
  if (!drm__dim_ok(n) || !drm__dim_ok(m) || !drm__dim_ok(k)) return 0;
  nn = (size_t)n * n;
  /* L, M^-1 Jj^T, M^-1 Jn^T, A^T; then the denoising's scratch, or for the offset B, B+, y, z and
   * pinv's scratch */
  {
    size_t offset_part = 2 * (size_t)n * k + (size_t)n + k + drm_pinv_work_size(k, n), dn = denoise_work(n, m);
    return nn + 2 * (size_t)n * m + (size_t)n * k + (offset_part > dn ? offset_part : dn);
  }
}

/* A^T (n x m) from M's Cholesky factor: Xj = M^-1 Jj^T = E^T, Xn = M^-1 Jn^T = B^T (destroyed),
 * A^T = (I - B+ B) E^T = Xj - Q Q^T Xj with Q a basis of B's row space */
static int drm_core(int n, int m, int k, const double *L, const double *Jj, const double *Jn, double rtol,
                    double *Xj, double *Xn, double *At, int *rank_b, int transposed) {
  int st;
  if (transposed) {
    /* Jj and Jn given as Jj^T (n x m) and Jn^T (n x k) */
    memcpy(Xj, Jj, sizeof(double) * (size_t)n * m);
    memcpy(Xn, Jn, sizeof(double) * (size_t)n * k);
    if ((st = drm__cholesky_solve(n, L, m, Xj)) != DRM_OK) return st;
    if ((st = drm__cholesky_solve(n, L, k, Xn)) != DRM_OK) return st;
  } else {
    if ((st = solve_transposed(n, m, L, Jj, Xj)) != DRM_OK) return st;
    if ((st = solve_transposed(n, k, L, Jn, Xn)) != DRM_OK) return st;
  }
  return project_out(n, m, k, Xn, Xj, rtol, At, rank_b);
}

int drm_drme_matrix(int n, int m, int k, const double *M, const double *Jj, const double *Jn, const double *jdqd_j,
                   const double *jdqd_n, const double *rnd, double rtol, double *A, double *offset, int *rank_b,
                   double *work, size_t nwork) {
  double *L, *Xj, *Xn, *At;
  int st, i, j;
  if (M == NULL || Jj == NULL || Jn == NULL || A == NULL || work == NULL) return DRM_ERR_NULL;
  if (offset != NULL && (jdqd_j == NULL || jdqd_n == NULL || rnd == NULL)) return DRM_ERR_NULL;
  if (!drm__dim_ok(n) || !drm__dim_ok(m) || !drm__dim_ok(k)) return DRM_ERR_DIM;
  if (!drm__rtol_ok(rtol)) return DRM_ERR_DOMAIN;
  if (nwork < drm_drme_work_size(n, m, k)) return DRM_ERR_WORKSPACE;
  if (!drm__all_finite((size_t)n * n, M) || !drm__all_finite((size_t)m * n, Jj) ||
      !drm__all_finite((size_t)k * n, Jn))
    return DRM_ERR_NONFINITE;
  if (offset != NULL &&
      (!drm__all_finite((size_t)m, jdqd_j) || !drm__all_finite((size_t)k, jdqd_n) || !drm__all_finite((size_t)k, rnd)))
    return DRM_ERR_NONFINITE;
  L = work;
  Xj = L + (size_t)n * n;
  Xn = Xj + (size_t)n * m;
  At = Xn + (size_t)n * k;
  if ((st = drm_cholesky(n, M, L)) != DRM_OK) return st;
  if ((st = drm_core(n, m, k, L, Jj, Jn, rtol, Xj, Xn, At, rank_b, 0)) != DRM_OK) return st;
  st = denoise(n, m, At, noise_floor(n, m, Xj), At + (size_t)n * m, nwork - (size_t)(At + (size_t)n * m - work));
  if (st != DRM_OK) return st;
  if (offset != NULL) {
    /* o = J_j' q' + E B+ (r_nd'' - J_n' q'), E = Xj^T; B is rebuilt since Xn was consumed */
    double *B = At + (size_t)n * m, *Bp = B + (size_t)n * k, *y = Bp + (size_t)n * k, *z = y + k, *pw = z + n;
    double *Xn2 = Bp; /* M^-1 Jn^T again, then transposed into B */
    if ((st = solve_transposed(n, k, L, Jn, Xn2)) != DRM_OK) return st;
    transpose(n, k, Xn2, B);
    st = drm_pinv(k, n, B, rtol, Bp, NULL, pw, nwork - (size_t)(pw - work));
    if (st != DRM_OK) return st;
    for (i = 0; i < k; ++i) y[i] = rnd[i] - jdqd_n[i];
    matmul(n, k, 1, Bp, y, z);
    for (i = 0; i < m; ++i) {
      double v = jdqd_j[i];
      for (j = 0; j < n; ++j) v += Xj[j + (size_t)i * n] * z[j];
      offset[i] = v;
    }
    if (!drm__all_finite((size_t)m, offset)) return DRM_ERR_OVERFLOW;
  }
  transpose(n, m, At, A);
  if (!drm__all_finite((size_t)m * n, A)) return DRM_ERR_OVERFLOW;
  return DRM_OK;
}

int drm_ellipsoid_volume(int r, const double *s, double *volume) {
  double v;
  int i, direct = 1;
  if (volume == NULL || (r > 0 && s == NULL)) return DRM_ERR_NULL;
  if (r < 0 || r > DRM_MAX_DIM) return DRM_ERR_DIM;
  if (r > 0 && !drm__all_finite((size_t)r, s)) return DRM_ERR_NONFINITE;
  for (i = 0; i < r; ++i)
    if (s[i] < 0.0) return DRM_ERR_DOMAIN;
  /* no volume without dimensions, or with a zero semi-axis (whatever the others' size) */
  for (i = 0; i < r; ++i)
    if (s[i] == 0.0) r = 0;
  if (r == 0) {
    *volume = 0.0;
    return DRM_OK;
  }
  /* the unit r-ball's volume, pi^(r/2) / Gamma(r/2 + 1), times the semi-axes: directly while
   * every partial product is a normal double, else through logarithms (Gamma overflows past
   * r = 340; the product of large or small semi-axes can overflow or underflow on the way) */
  v = pow(M_PI_VALUE, 0.5 * r) / tgamma(0.5 * r + 1.0);
  if (!isnormal(v)) direct = 0;
  for (i = 0; i < r && direct; ++i) {
    v *= s[i];
    if (!isnormal(v)) direct = 0;
  }
  if (!direct) {
    /* log V_r by V_0 = 1, V_1 = 2, V_r = V_(r-2) 2 pi / r */
    double lv = (r % 2) ? log(2.0) : 0.0;
    for (i = (r % 2) ? 3 : 2; i <= r; i += 2) lv += log(2.0 * M_PI_VALUE / i);
    for (i = 0; i < r; ++i) lv += log(s[i]);
    v = exp(lv);
  }
  if (!isfinite(v)) return DRM_ERR_OVERFLOW;
  *volume = v;
  return DRM_OK;
}

size_t drm_ellipsoid_work_size(int m, int n) {
  size_t p = (size_t)(m < n ? m : n);
  if (!drm__dim_ok(m) || !drm__dim_ok(n)) return 0;
  return (size_t)m * p + (size_t)n * p + drm_svd_work_size(m, n);
}

int drm_ellipsoid_analyze(int m, int n, const double *A, double rtol, double *s, double *axes, drm_ellipsoid *out,
                          double *work, size_t nwork) {
  int p, r, i, st;
  double *U, *V, measure = 1.0, volume = 0.0;
  if (A == NULL || s == NULL || work == NULL) return DRM_ERR_NULL;
  if (!drm__dim_ok(m) || !drm__dim_ok(n)) return DRM_ERR_DIM;
  if (!drm__rtol_ok(rtol)) return DRM_ERR_DOMAIN;
  if (nwork < drm_ellipsoid_work_size(m, n)) return DRM_ERR_WORKSPACE;
  p = m < n ? m : n;
  U = work;
  V = U + (size_t)m * p;
  st = drm_svd(m, n, A, U, s, V, V + (size_t)n * p, nwork - ((size_t)m * p + (size_t)n * p));
  if (st != DRM_OK) return st;
  r = drm__rank(p, s, rtol);
  for (i = 0; i < r; ++i) measure *= s[i];
  if (r == 0) measure = 0.0;
  if (!isfinite(measure)) return DRM_ERR_OVERFLOW;
  if ((st = drm_ellipsoid_volume(r, s, &volume)) != DRM_OK) return st;
  if (axes != NULL) memcpy(axes, U, sizeof(double) * (size_t)m * p);
  if (out != NULL) {
    out->rank = r;
    out->measure = measure;
    out->volume = volume;
  }
  return DRM_OK;
}

int drm_reach(int m, int n, const double *A, const double *d, double *reach) {
  int i, j, e = 0;
  size_t x;
  double nd = 0.0, acc = 0.0, amax = 0.0, r;
  if (A == NULL || d == NULL || reach == NULL) return DRM_ERR_NULL;
  if (!drm__dim_ok(m) || !drm__dim_ok(n)) return DRM_ERR_DIM;
  if (!drm__all_finite((size_t)m * n, A) || !drm__all_finite((size_t)m, d)) return DRM_ERR_NONFINITE;
  for (i = 0; i < m; ++i) nd += d[i] * d[i];
  if (fabs(sqrt(nd) - 1.0) > 1e-9) return DRM_ERR_DOMAIN;
  /* on A / 2^e (exact), its largest entry in [0.5, 1), the squares neither overflow nor vanish */
  for (x = 0; x < (size_t)m * n; ++x) amax = fmax(amax, fabs(A[x]));
  if (amax > 0.0) (void)frexp(amax, &e);
  for (j = 0; j < n; ++j) {
    double v = 0.0;
    for (i = 0; i < m; ++i) v += ldexp(A[i + (size_t)j * m], -e) * d[i];
    acc += v * v;
  }
  r = ldexp(sqrt(acc), e);
  if (!isfinite(r)) return DRM_ERR_OVERFLOW;
  *reach = r;
  return DRM_OK;
}

int drm_drmsi(int count, const double *weights, const double *volumes, double *out) {
  int i;
  double acc = 0.0;
  if (weights == NULL || volumes == NULL || out == NULL) return DRM_ERR_NULL;
  if (!drm__dim_ok(count)) return DRM_ERR_DIM;
  if (!drm__all_finite((size_t)count, weights) || !drm__all_finite((size_t)count, volumes)) return DRM_ERR_NONFINITE;
  for (i = 0; i < count; ++i) acc += weights[i] * volumes[i];
  if (!isfinite(acc)) return DRM_ERR_OVERFLOW;
  *out = acc;
  return DRM_OK;
}

/* ---- maps ---------------------------------------------------------------------------------- */

int drm__spec_ok(const drm_model *model, const drm_map_spec *s) {
  int i;
  if (s->point_j < 0 || s->point_j >= model->npoints || s->point_n < 0 || s->point_n >= model->npoints) return 0;
  if (s->m < 1 || s->m > 6 || s->k < 1 || s->k > 6) return 0;
  for (i = 0; i < s->m; ++i)
    if (s->rows_j[i] < 0 || s->rows_j[i] > 5) return 0;
  for (i = 0; i < s->k; ++i)
    if (s->rows_n[i] < 0 || s->rows_n[i] > 5) return 0;
  return 1;
}

size_t drm__map_point_work_size(int n, int m, int k) {
  /* L, Xj, Xn, Y, T, G */
  return (size_t)n * n + 3 * (size_t)n * m + 2 * (size_t)n * k;
}

size_t drm_map_work_size(const drm_model *model, const drm_map_spec *spec) {
  int n, m, k;
  if (model == NULL || spec == NULL || !drm__dim_ok(model->nv) || !drm__spec_ok(model, spec)) return 0;
  n = model->nv;
  m = spec->m;
  k = spec->k;
  /* M, J (6 npoints x n), Jj^T, Jn^T, then drm__map_point's L, Xj, Xn, Y, T, G; or (the
   * fixed-size path) M, J, Jj^T, Jn^T of two configurations */
  return DRM__MAP_LANES * ((size_t)n * n + 6 * (size_t)model->npoints * n + (size_t)n * m + (size_t)n * k) +
         drm__map_point_work_size(n, m, k) + 6;
}

/* singular values at the projection's rounding level are zero (as denoise() makes them) */
static void drop_noise(int p, double *s, double floor) {
  int i;
  for (i = 0; i < p; ++i)
    if (s[i] <= floor) s[i] = 0.0;
}

/* product of the singular values above the tolerance; 0 when none is */
static double measure_of(int p, const double *s, double rtol, int *rank) {
  int r = drm__rank(p, s, rtol), i;
  double w = 1.0;
  for (i = 0; i < r; ++i) w *= s[i];
  if (rank != NULL) *rank = r;
  return r == 0 ? 0.0 : w;
}

int drm__map_point(int n, int m, int k, const double *M, const double *JjT, const double *JnT, double rtol,
                   int general, double *rmm, int *rank_rme, double *sv_rme, double *drmm, int *rank_drm,
                   double *sv_drm, double *work) {
  int p = m < n ? m : n, r, st;
  double s[6], *L = work, *Xj = L + (size_t)n * n, *Xn = Xj + (size_t)n * m, *Y = Xn + (size_t)n * k;
  double *T = Y + (size_t)n * k, *G = T + (size_t)n * m;
  if (!general && DRM__MAP_FIXED_SHAPE(n, m, k))
    return drm__map_point_fixed(M, JjT, JnT, rtol, rmm, rank_rme, sv_rme, drmm, rank_drm, sv_drm);
  /* RME: R^T = Jj^T - W W^T Jj^T */
  memcpy(Y, JnT, sizeof(double) * (size_t)n * k);
  if ((st = project_out(n, m, k, Y, JjT, rtol, T, NULL)) != DRM_OK) return st;
  if ((st = singular_values(n, m, T, s, G)) != DRM_OK) return st;
  drop_noise(p, s, noise_floor(n, m, JjT));
  *rmm = measure_of(p, s, rtol, &r);
  if (rank_rme != NULL) *rank_rme = r;
  if (sv_rme != NULL) memcpy(sv_rme, s, sizeof(double) * (size_t)p);
  /* DRM: A^T = (I - B+ B) M^-1 Jj^T */
  /* the kernel's outputs need no finiteness pass: drm__cholesky refuses a non-finite pivot */
  if ((st = drm__cholesky(n, M, L)) != DRM_OK) return st;
  if ((st = drm_core(n, m, k, L, JjT, JnT, rtol, Xj, Xn, T, NULL, 1)) != DRM_OK) return st;
  if ((st = singular_values(n, m, T, s, G)) != DRM_OK) return st;
  drop_noise(p, s, noise_floor(n, m, Xj));
  *drmm = measure_of(p, s, rtol, &r);
  if (rank_drm != NULL) *rank_drm = r;
  if (sv_drm != NULL) memcpy(sv_drm, s, sizeof(double) * (size_t)p);
  return DRM_OK;
}

int drm_reconfiguration_map(const drm_model *model, drm_data *wk, const drm_map_spec *spec, int count,
                            const double *Q, double *drmm, double *rmm, int *rank_drm, int *rank_rme,
                            double *sv_drm, double *sv_rme, int *failed_at, double *work, size_t nwork) {
  int n, m, k, p, c, i, j, kMJ, kM, kJj, kJn, st = DRM_OK;
  drm_int aMJ = 0, rMJ = 0, aM = 0, rM = 0, aJj = 0, rJj = 0, aJn = 0, rJn = 0;
  double *M, *J, *JjT, *JnT, *pw;
  size_t rowsJ;
  if (failed_at != NULL) *failed_at = -1;
  if (model == NULL || wk == NULL || spec == NULL || Q == NULL || drmm == NULL || rmm == NULL || work == NULL)
    return DRM_ERR_NULL;
  if (!drm__dim_ok(model->nv) || !drm__spec_ok(model, spec) || count < 0) return DRM_ERR_DIM;
  if (!drm__rtol_ok(spec->rtol)) return DRM_ERR_DOMAIN;
  if (nwork < drm_map_work_size(model, spec)) return DRM_ERR_WORKSPACE;
  n = model->nv;
  m = spec->m;
  k = spec->k;
  p = m < n ? m : n;
  rowsJ = 6 * (size_t)model->npoints;
  /* one combined call where the model has it, else M and the two Jacobians apart */
  kMJ = drm_find_kernel(model, DRM_KERNEL_MASS_JACOBIANS, -1);
  kM = drm_find_kernel(model, DRM_KERNEL_MASS_MATRIX, -1);
  kJj = drm_find_kernel(model, DRM_KERNEL_JACOBIAN, spec->point_j);
  kJn = drm_find_kernel(model, DRM_KERNEL_JACOBIAN, spec->point_n);
  if (kMJ < 0 && (kM < 0 || kJj < 0 || kJn < 0)) return DRM_ERR_NOT_FOUND;
  M = work;
  J = M + (size_t)n * n;
  JjT = J + rowsJ * n;
  JnT = JjT + (size_t)n * m;
  pw = JnT + (size_t)n * k;
  /* the checks of a kernel call that do not depend on q, once for the whole map (the first
   * configuration's status, as a call per configuration would give) */
  if (count > 0) {
    if (kMJ >= 0) st = drm__kernel_prepare(model, wk, kMJ, &aMJ, &rMJ);
    else if ((st = drm__kernel_prepare(model, wk, kM, &aM, &rM)) == DRM_OK &&
             (st = drm__kernel_prepare(model, wk, kJj, &aJj, &rJj)) == DRM_OK)
      st = drm__kernel_prepare(model, wk, kJn, &aJn, &rJn);
    if (st != DRM_OK) {
      if (failed_at != NULL) *failed_at = 0;
      return st;
    }
  }
  /* the 4-link arm's shape: two configurations at a time in fixed-size code (map_fixed.c) */
  if (kMJ >= 0 && DRM__MAP_FIXED_SHAPE(n, m, k)) {
    st = drm__map_fixed(model, wk, spec, kMJ, aMJ, rMJ, count, Q, drmm, rmm, rank_drm, rank_rme, sv_drm, sv_rme,
                        work, &c);
    if (st != DRM_OK && failed_at != NULL) *failed_at = c;
    return st;
  }
  for (c = 0; c < count; ++c) {
    const double *in[1];
    double *out[2];
    in[0] = Q + (size_t)c * n;
    out[0] = M;
    if (kMJ >= 0) {
      out[1] = J;
      if ((st = drm__kernel_run(model, wk, kMJ, aMJ, rMJ, in, out)) != DRM_OK) break;
      /* the task rows of the two points' Jacobians, transposed: column i of JjT is row i of J_j */
      for (j = 0; j < n; ++j) {
        const double *col = J + rowsJ * j;
        for (i = 0; i < m; ++i) JjT[j + (size_t)i * n] = col[6 * (size_t)spec->point_j + spec->rows_j[i]];
        for (i = 0; i < k; ++i) JnT[j + (size_t)i * n] = col[6 * (size_t)spec->point_n + spec->rows_n[i]];
      }
    } else {
      /* J holds one point's 6 x n Jacobian at a time */
      if ((st = drm__kernel_run(model, wk, kM, aM, rM, in, out)) != DRM_OK) break;
      out[0] = J;
      if ((st = drm__kernel_run(model, wk, kJj, aJj, rJj, in, out)) != DRM_OK) break;
      for (j = 0; j < n; ++j)
        for (i = 0; i < m; ++i) JjT[j + (size_t)i * n] = J[6 * (size_t)j + spec->rows_j[i]];
      if ((st = drm__kernel_run(model, wk, kJn, aJn, rJn, in, out)) != DRM_OK) break;
      for (j = 0; j < n; ++j)
        for (i = 0; i < k; ++i) JnT[j + (size_t)i * n] = J[6 * (size_t)j + spec->rows_n[i]];
    }
    st = drm__map_point(n, m, k, M, JjT, JnT, spec->rtol, 0, rmm + c, rank_rme != NULL ? rank_rme + c : NULL,
                        sv_rme != NULL ? sv_rme + (size_t)c * p : NULL, drmm + c,
                        rank_drm != NULL ? rank_drm + c : NULL, sv_drm != NULL ? sv_drm + (size_t)c * p : NULL, pw);
    if (st != DRM_OK) break;
  }
  if (st != DRM_OK && failed_at != NULL) *failed_at = c;
  return st;
}
