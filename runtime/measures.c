/* measures.c: the matrices of the DME, RME and DRM, their ellipsoids, and maps over many
 * configurations. Notation as in drm.h and the paper's eqs. (8)-(24). */
#include <math.h>
#include <string.h>

#include "drm.h"
#include "internal.h"

#define M_PI_VALUE 3.14159265358979323846

static size_t max2(size_t a, size_t b) { return a > b ? a : b; }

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

size_t drm_dme_work(int n, int m) {
  if (!drm__dim_ok(n) || !drm__dim_ok(m)) return 0;
  return (size_t)n * n + (size_t)n * m;
}

int drm_dme_matrix(int n, int m, const double *M, const double *Jj, double *E, double *work, size_t nwork) {
  double *L, *X;
  int st;
  if (M == NULL || Jj == NULL || E == NULL || work == NULL) return DRM_ERR_NULL;
  if (!drm__dim_ok(n) || !drm__dim_ok(m)) return DRM_ERR_DIM;
  if (nwork < drm_dme_work(n, m)) return DRM_ERR_WORKSPACE;
  if (!drm__all_finite((size_t)n * n, M) || !drm__all_finite((size_t)m * n, Jj)) return DRM_ERR_NONFINITE;
  L = work;
  X = L + (size_t)n * n;
  if ((st = drm_cholesky(n, M, L)) != DRM_OK) return st;
  if ((st = solve_transposed(n, m, L, Jj, X)) != DRM_OK) return st;
  transpose(n, m, X, E);
  return DRM_OK;
}

size_t drm_rme_work(int n, int m, int k) {
  if (!drm__dim_ok(n) || !drm__dim_ok(m) || !drm__dim_ok(k)) return 0;
  return (size_t)n * n + drm_nullspace_projector_work(k, n);
}

int drm_rme_matrix(int n, int m, int k, const double *Jj, const double *Jn, double rtol, double *R, int *rank_n,
                   double *work, size_t nwork) {
  double *P;
  int st;
  if (Jj == NULL || Jn == NULL || R == NULL || work == NULL) return DRM_ERR_NULL;
  if (!drm__dim_ok(n) || !drm__dim_ok(m) || !drm__dim_ok(k)) return DRM_ERR_DIM;
  if (!drm__rtol_ok(rtol)) return DRM_ERR_DOMAIN;
  if (nwork < drm_rme_work(n, m, k)) return DRM_ERR_WORKSPACE;
  if (!drm__all_finite((size_t)m * n, Jj) || !drm__all_finite((size_t)k * n, Jn)) return DRM_ERR_NONFINITE;
  P = work;
  st = drm_nullspace_projector(k, n, Jn, rtol, P, rank_n, P + (size_t)n * n, nwork - (size_t)n * n);
  if (st != DRM_OK) return st;
  matmul(m, n, n, Jj, P, R);
  return DRM_OK;
}

size_t drm_drm_work(int n, int m, int k) {
  size_t nn, base;
  if (!drm__dim_ok(n) || !drm__dim_ok(m) || !drm__dim_ok(k)) return 0;
  nn = (size_t)n * n;
  /* L, M^-1 Jj^T, E, M^-1 Jn^T, B, P, then either the projector's or B+'s scratch */
  base = nn + 2 * (size_t)n * m + 2 * (size_t)n * k + nn;
  return base + max2(drm_nullspace_projector_work(k, n), (size_t)n * k + drm_pinv_work(k, n) + (size_t)n + k);
}

int drm_drm_matrix(int n, int m, int k, const double *M, const double *Jj, const double *Jn, const double *jdqd_j,
                   const double *jdqd_n, const double *rnd, double rtol, double *A, double *offset, int *rank_b,
                   double *work, size_t nwork) {
  double *L, *Xj, *E, *Xn, *B, *P, *scratch;
  size_t used;
  int st, i, j;
  if (M == NULL || Jj == NULL || Jn == NULL || A == NULL || work == NULL) return DRM_ERR_NULL;
  if (offset != NULL && (jdqd_j == NULL || jdqd_n == NULL || rnd == NULL)) return DRM_ERR_NULL;
  if (!drm__dim_ok(n) || !drm__dim_ok(m) || !drm__dim_ok(k)) return DRM_ERR_DIM;
  if (!drm__rtol_ok(rtol)) return DRM_ERR_DOMAIN;
  if (nwork < drm_drm_work(n, m, k)) return DRM_ERR_WORKSPACE;
  if (!drm__all_finite((size_t)n * n, M) || !drm__all_finite((size_t)m * n, Jj) ||
      !drm__all_finite((size_t)k * n, Jn))
    return DRM_ERR_NONFINITE;
  if (offset != NULL &&
      (!drm__all_finite((size_t)m, jdqd_j) || !drm__all_finite((size_t)k, jdqd_n) || !drm__all_finite((size_t)k, rnd)))
    return DRM_ERR_NONFINITE;
  L = work;
  Xj = L + (size_t)n * n;
  E = Xj + (size_t)n * m;
  Xn = E + (size_t)n * m;
  B = Xn + (size_t)n * k;
  P = B + (size_t)n * k;
  scratch = P + (size_t)n * n;
  used = (size_t)(scratch - work);
  if ((st = drm_cholesky(n, M, L)) != DRM_OK) return st;
  if ((st = solve_transposed(n, m, L, Jj, Xj)) != DRM_OK) return st;
  if ((st = solve_transposed(n, k, L, Jn, Xn)) != DRM_OK) return st;
  transpose(n, m, Xj, E); /* E = J_j M^-1 (m x n) */
  transpose(n, k, Xn, B); /* B = J_n M^-1 (k x n) */
  st = drm_nullspace_projector(k, n, B, rtol, P, rank_b, scratch, nwork - used);
  if (st != DRM_OK) return st;
  if (offset != NULL) {
    /* o = J_j' q' + E B+ (r_nd'' - J_n' q') */
    double *Bp = scratch, *y = Bp + (size_t)n * k, *z = y + k, *pw = z + n;
    st = drm_pinv(k, n, B, rtol, Bp, NULL, pw, nwork - used - ((size_t)n * k + (size_t)n + k));
    if (st != DRM_OK) return st;
    for (i = 0; i < k; ++i) y[i] = rnd[i] - jdqd_n[i];
    matmul(n, k, 1, Bp, y, z);
    for (i = 0; i < m; ++i) {
      double v = jdqd_j[i];
      for (j = 0; j < n; ++j) v += E[i + (size_t)j * m] * z[j];
      offset[i] = v;
    }
  }
  matmul(m, n, n, E, P, A);
  return DRM_OK;
}

int drm_ellipsoid_volume(int r, const double *s, double *volume) {
  double v;
  int i;
  if (volume == NULL || (r > 0 && s == NULL)) return DRM_ERR_NULL;
  if (r < 0 || r > DRM_MAX_DIM) return DRM_ERR_DIM;
  if (r > 0 && !drm__all_finite((size_t)r, s)) return DRM_ERR_NONFINITE;
  if (r == 0) {
    *volume = 0.0;
    return DRM_OK;
  }
  /* the unit r-ball's volume, pi^(r/2) / Gamma(r/2 + 1), times the semi-axes */
  v = pow(M_PI_VALUE, 0.5 * r) / tgamma(0.5 * r + 1.0);
  for (i = 0; i < r; ++i) {
    if (s[i] < 0.0) return DRM_ERR_DOMAIN;
    v *= s[i];
  }
  *volume = v;
  return DRM_OK;
}

size_t drm_ellipsoid_work(int m, int n) {
  size_t p = (size_t)(m < n ? m : n);
  if (!drm__dim_ok(m) || !drm__dim_ok(n)) return 0;
  return (size_t)m * p + (size_t)n * p + drm_svd_work(m, n);
}

int drm_ellipsoid_analyze(int m, int n, const double *A, double rtol, double *s, double *axes, drm_ellipsoid *out,
                          double *work, size_t nwork) {
  int p, r, i, st;
  double *U, *V, measure = 1.0, volume = 0.0;
  if (A == NULL || s == NULL || work == NULL) return DRM_ERR_NULL;
  if (!drm__dim_ok(m) || !drm__dim_ok(n)) return DRM_ERR_DIM;
  if (!drm__rtol_ok(rtol)) return DRM_ERR_DOMAIN;
  if (nwork < drm_ellipsoid_work(m, n)) return DRM_ERR_WORKSPACE;
  p = m < n ? m : n;
  U = work;
  V = U + (size_t)m * p;
  st = drm_svd(m, n, A, U, s, V, V + (size_t)n * p, nwork - ((size_t)m * p + (size_t)n * p));
  if (st != DRM_OK) return st;
  r = drm__rank(p, s, rtol);
  for (i = 0; i < r; ++i) measure *= s[i];
  if (r == 0) measure = 0.0;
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
  int i, j;
  double nd = 0.0, acc = 0.0;
  if (A == NULL || d == NULL || reach == NULL) return DRM_ERR_NULL;
  if (!drm__dim_ok(m) || !drm__dim_ok(n)) return DRM_ERR_DIM;
  if (!drm__all_finite((size_t)m * n, A) || !drm__all_finite((size_t)m, d)) return DRM_ERR_NONFINITE;
  for (i = 0; i < m; ++i) nd += d[i] * d[i];
  if (fabs(sqrt(nd) - 1.0) > 1e-9) return DRM_ERR_DOMAIN;
  for (j = 0; j < n; ++j) {
    double v = 0.0;
    for (i = 0; i < m; ++i) v += A[i + (size_t)j * m] * d[i];
    acc += v * v;
  }
  *reach = sqrt(acc);
  return DRM_OK;
}

int drm_drmsi(int count, const double *weights, const double *volumes, double *out) {
  int i;
  double acc = 0.0;
  if (weights == NULL || volumes == NULL || out == NULL) return DRM_ERR_NULL;
  if (!drm__dim_ok(count)) return DRM_ERR_DIM;
  if (!drm__all_finite((size_t)count, weights) || !drm__all_finite((size_t)count, volumes)) return DRM_ERR_NONFINITE;
  for (i = 0; i < count; ++i) acc += weights[i] * volumes[i];
  *out = acc;
  return DRM_OK;
}

/* ---- maps ---------------------------------------------------------------------------------- */

static int spec_ok(const drm_model *model, const drm_map_spec *s) {
  int i;
  if (s->point_j < 0 || s->point_j >= model->npoints || s->point_n < 0 || s->point_n >= model->npoints) return 0;
  if (s->m < 1 || s->m > 6 || s->k < 1 || s->k > 6) return 0;
  for (i = 0; i < s->m; ++i)
    if (s->rows_j[i] < 0 || s->rows_j[i] > 5) return 0;
  for (i = 0; i < s->k; ++i)
    if (s->rows_n[i] < 0 || s->rows_n[i] > 5) return 0;
  return 1;
}

size_t drm_map_work(const drm_model *model, const drm_map_spec *spec) {
  int n, m, k, p;
  size_t nn;
  if (model == NULL || spec == NULL || !drm__dim_ok(model->nv) || !spec_ok(model, spec)) return 0;
  n = model->nv;
  m = spec->m;
  k = spec->k;
  p = m < n ? m : n;
  nn = (size_t)n * n;
  return nn + 12 * (size_t)n + (size_t)(m + k) * n + 2 * (size_t)m * n + (size_t)p +
         max2(max2(drm_drm_work(n, m, k), drm_rme_work(n, m, k)), drm_ellipsoid_work(m, n));
}

int drm_reconfiguration_map(const drm_model *model, drm_work *wk, const drm_map_spec *spec, int count,
                            const double *Q, double *drmm, double *rmm, int *rank_drm, int *rank_rme,
                            double *sv_drm, double *sv_rme, int *failed_at, double *work, size_t nwork) {
  int n, m, k, p, c, i, j, kM, kJj, kJn, st = DRM_OK;
  double *M, *Fj, *Fn, *Jj, *Jn, *A, *R, *s, *scratch;
  size_t used;
  if (failed_at != NULL) *failed_at = -1;
  if (model == NULL || wk == NULL || spec == NULL || Q == NULL || drmm == NULL || rmm == NULL || work == NULL)
    return DRM_ERR_NULL;
  if (!drm__dim_ok(model->nv) || !spec_ok(model, spec) || count < 0) return DRM_ERR_DIM;
  if (!drm__rtol_ok(spec->rtol)) return DRM_ERR_DOMAIN;
  if (nwork < drm_map_work(model, spec)) return DRM_ERR_WORKSPACE;
  n = model->nv;
  m = spec->m;
  k = spec->k;
  p = m < n ? m : n;
  kM = drm_find_kernel(model, DRM_KERNEL_MASS_MATRIX, -1);
  kJj = drm_find_kernel(model, DRM_KERNEL_JACOBIAN, spec->point_j);
  kJn = drm_find_kernel(model, DRM_KERNEL_JACOBIAN, spec->point_n);
  if (kM < 0) return kM;
  if (kJj < 0) return kJj;
  if (kJn < 0) return kJn;
  M = work;
  Fj = M + (size_t)n * n;
  Fn = Fj + 6 * (size_t)n;
  Jj = Fn + 6 * (size_t)n;
  Jn = Jj + (size_t)m * n;
  A = Jn + (size_t)k * n;
  R = A + (size_t)m * n;
  s = R + (size_t)m * n;
  scratch = s + p;
  used = (size_t)(scratch - work);
  for (c = 0; c < count; ++c) {
    const double *q = Q + (size_t)c * n;
    const double *in[1];
    double *out[1];
    drm_ellipsoid e;
    int rb = 0, rn = 0;
    in[0] = q;
    out[0] = M;
    if ((st = drm_kernel_eval(model, wk, kM, in, out)) != DRM_OK) break;
    out[0] = Fj;
    if ((st = drm_kernel_eval(model, wk, kJj, in, out)) != DRM_OK) break;
    out[0] = Fn;
    if ((st = drm_kernel_eval(model, wk, kJn, in, out)) != DRM_OK) break;
    /* the task rows of the 6-row Jacobians */
    for (j = 0; j < n; ++j) {
      for (i = 0; i < m; ++i) Jj[i + (size_t)j * m] = Fj[spec->rows_j[i] + 6 * (size_t)j];
      for (i = 0; i < k; ++i) Jn[i + (size_t)j * k] = Fn[spec->rows_n[i] + 6 * (size_t)j];
    }
    st = drm_drm_matrix(n, m, k, M, Jj, Jn, NULL, NULL, NULL, spec->rtol, A, NULL, &rb, scratch, nwork - used);
    if (st != DRM_OK) break;
    st = drm_rme_matrix(n, m, k, Jj, Jn, spec->rtol, R, &rn, scratch, nwork - used);
    if (st != DRM_OK) break;
    if ((st = drm_ellipsoid_analyze(m, n, A, spec->rtol, s, NULL, &e, scratch, nwork - used)) != DRM_OK) break;
    drmm[c] = e.measure;
    if (rank_drm != NULL) rank_drm[c] = e.rank;
    if (sv_drm != NULL) memcpy(sv_drm + (size_t)c * p, s, sizeof(double) * (size_t)p);
    if ((st = drm_ellipsoid_analyze(m, n, R, spec->rtol, s, NULL, &e, scratch, nwork - used)) != DRM_OK) break;
    rmm[c] = e.measure;
    if (rank_rme != NULL) rank_rme[c] = e.rank;
    if (sv_rme != NULL) memcpy(sv_rme + (size_t)c * p, s, sizeof(double) * (size_t)p);
  }
  if (st != DRM_OK && failed_at != NULL) *failed_at = c;
  return st;
}
