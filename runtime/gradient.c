/* gradient.c: the gradients of the measures (DMM, RMM, DRMM) and of their ellipsoids' volumes,
 * with respect to the measures' matrices' inputs M, J_j, J_n (drm_measure_adjoint) and to the
 * configuration q (drm_measure_gradient). Notation as in status.h and measures.h.
 *
 * With X = F P the measure's matrix (F = J_j M^-1 or J_j; P = I - G^+ G, G = J_n M^-1 or J_n; P = I
 * for the DMM), w = prod_{i<r} s_i(X) and Xbar = dw/dX = w (X_r^+)^T = sum_i (w / s_i) u_i v_i^T:
 *   Fbar = Xbar P,   Gbar = -(G^+)^T (F^T Fbar + Xbar^T X)      (from dP = -(G^+ dG P + its transpose))
 * and through F = J M^-1 (dF = dJ M^-1 - F dM M^-1): Jbar = Fbar M^-1, Mbar -= F^T Jbar. */
#include <float.h>
#include <math.h>
#include <string.h>

#include "gradient.h"
#include "linalg.h"
#include "map.h"
#include "measures.h"
#include "internal.h"

/* a singular value within this factor of its rank threshold makes the rank ambiguous */
#define RANK_BAND 4.0
/* the CENTRAL method's step [rad]: about eps^(1/3), central differences' best for O(1) curvature */
#define FD_STEP 1e-6

/* C (r x c) = op(A) op(B), op(A) (r x s), op(B) (s x c); ta, tb: A, B given transposed */
static void mul(int r, int s, int c, const double *A, int ta, const double *B, int tb, double *C) {
  int i, j, p;
  for (j = 0; j < c; ++j)
    for (i = 0; i < r; ++i) {
      double v = 0.0;
      for (p = 0; p < s; ++p)
        v += (ta ? A[p + (size_t)i * s] : A[i + (size_t)p * r]) * (tb ? B[j + (size_t)p * c] : B[p + (size_t)j * s]);
      C[i + (size_t)j * r] = v;
    }
}

/* Y (r x n) = Z (r x n) M^-1 given M's Cholesky factor L; X (n x r) scratch */
static int right_solve(int n, int r, const double *L, const double *Z, double *Y, double *X) {
  int i, j, st;
  for (j = 0; j < r; ++j)
    for (i = 0; i < n; ++i) X[i + (size_t)j * n] = Z[j + (size_t)i * r];
  if ((st = drm__cholesky_solve(n, L, r, X)) != DRM_OK) return st;
  for (j = 0; j < n; ++j)
    for (i = 0; i < r; ++i) Y[i + (size_t)j * r] = X[j + (size_t)i * n];
  return DRM_OK;
}

/* rank of a descending spectrum s (p) at threshold t, or -1 if a value lies within RANK_BAND of t */
static int banded_rank(int p, const double *s, double t) {
  int i, r = 0;
  for (i = 0; i < p; ++i) {
    if (t > 0.0 && s[i] > t / RANK_BAND && s[i] <= RANK_BAND * t) return -1;
    if (s[i] > t && s[i] > 0.0) ++r;
  }
  return r;
}

static size_t max2(size_t a, size_t b) { return a > b ? a : b; }

size_t drm_measure_adjoint_work_size(int n, int m, int k) {
  size_t nn, pm, pk;
  if (!drm__dim_ok(n) || !drm__dim_ok(m) || !drm__dim_ok(k)) return 0;
  nn = (size_t)n * n;
  pm = (size_t)(m < n ? m : n);
  pk = (size_t)(k < n ? k : n);
  /* L, X, F, G, Ub sb Vb, G+, P, X, U s V, Xbar, Fbar, T, two (k x m), Jjbar, Jnbar, Mbar; svd's */
  return nn + (size_t)n * (size_t)(m > k ? m : k) + (size_t)m * n + (size_t)k * n + (size_t)k * pk + pk +
         (size_t)n * pk + (size_t)n * k + nn + (size_t)m * n + (size_t)m * pm + pm + (size_t)n * pm +
         2 * (size_t)m * n + nn + 2 * (size_t)k * m + (size_t)m * n + (size_t)k * n + nn +
         max2(drm_svd_work_size(k, n), drm_svd_work_size(m, n));
}

int drm_measure_adjoint(int kind, int n, int m, int k, const double *M, const double *Jj, const double *Jn,
                        double rtol, double *Mbar, double *Jjbar, double *Jnbar, drm_ellipsoid *out, double *work,
                        size_t nwork) {
  double *L, *X, *F, *G, *Ub, *sb, *Vb, *Gp, *P, *A, *U, *s, *V, *Ab, *Fb, *T, *C1, *C2, *Jjb, *Jnb, *Mb, *sw;
  size_t nsw;
  int pm, pk, r, rb = 0, i, j, c, st, dyn, proj;
  double w = 1.0, vol = 0.0, floor = 0.0, t;
  if (Jj == NULL || work == NULL) return DRM_ERR_NULL;
  if (kind != DRM_MEASURE_DMM && kind != DRM_MEASURE_RMM && kind != DRM_MEASURE_DRMM) return DRM_ERR_DOMAIN;
  dyn = kind != DRM_MEASURE_RMM;
  proj = kind != DRM_MEASURE_DMM;
  if ((dyn && M == NULL) || (proj && Jn == NULL)) return DRM_ERR_NULL;
  if (!drm__dim_ok(n) || !drm__dim_ok(m) || !drm__dim_ok(k)) return DRM_ERR_DIM;
  if (!drm__rtol_ok(rtol)) return DRM_ERR_DOMAIN;
  if (nwork < drm_measure_adjoint_work_size(n, m, k)) return DRM_ERR_WORKSPACE;
  if ((dyn && !drm__all_finite((size_t)n * n, M)) || !drm__all_finite((size_t)m * n, Jj) ||
      (proj && !drm__all_finite((size_t)k * n, Jn)))
    return DRM_ERR_NONFINITE;
  pm = m < n ? m : n;
  pk = k < n ? k : n;
  L = work;
  X = L + (size_t)n * n;
  F = X + (size_t)n * (size_t)(m > k ? m : k);
  G = F + (size_t)m * n;
  Ub = G + (size_t)k * n;
  sb = Ub + (size_t)k * pk;
  Vb = sb + pk;
  Gp = Vb + (size_t)n * pk;
  P = Gp + (size_t)n * k;
  A = P + (size_t)n * n;
  U = A + (size_t)m * n;
  s = U + (size_t)m * pm;
  V = s + pm;
  Ab = V + (size_t)n * pm;
  Fb = Ab + (size_t)m * n;
  T = Fb + (size_t)m * n;
  C1 = T + (size_t)n * n;
  C2 = C1 + (size_t)k * m;
  Jjb = C2 + (size_t)k * m;
  Jnb = Jjb + (size_t)m * n;
  Mb = Jnb + (size_t)k * n;
  sw = Mb + (size_t)n * n;
  nsw = nwork - (size_t)(sw - work);

  /* F = J_j M^-1 (DMM, DRMM) or J_j; G = J_n M^-1 (DRMM) or J_n (RMM) */
  if (dyn) {
    if ((st = drm_cholesky(n, M, L)) != DRM_OK) return st;
    if ((st = right_solve(n, m, L, Jj, F, X)) != DRM_OK) return st;
    if (proj && (st = right_solve(n, k, L, Jn, G, X)) != DRM_OK) return st;
  } else {
    memcpy(F, Jj, sizeof(double) * (size_t)m * n);
    memcpy(G, Jn, sizeof(double) * (size_t)k * n);
  }
  /* the projection's rounding level, below which drm_drme_matrix and drm_rme_matrix drop directions */
  if (proj) floor = (double)(n + m) * DBL_EPSILON * drm__norm2(m * n, F);

  /* P = I - G+ G from G's SVD, G+ = Vb_r diag(1 / sb) Ub_r^T; its rank as project_out decides it */
  if (proj) {
    if ((st = drm_svd(k, n, G, Ub, sb, Vb, sw, nsw)) != DRM_OK) return st;
    rb = banded_rank(pk, sb, rtol * sb[0]);
    if (rb < 0) return DRM_ERR_RANK_CHANGE;
    for (j = 0; j < k; ++j)
      for (i = 0; i < n; ++i) {
        double v = 0.0;
        for (c = 0; c < rb; ++c) v += Vb[i + (size_t)c * n] * Ub[j + (size_t)c * k] / sb[c];
        Gp[i + (size_t)j * n] = v;
      }
    for (j = 0; j < n; ++j)
      for (i = 0; i < n; ++i) {
        double v = (i == j) ? 1.0 : 0.0;
        for (c = 0; c < rb; ++c) v -= Vb[i + (size_t)c * n] * Vb[j + (size_t)c * n];
        P[i + (size_t)j * n] = v;
      }
    mul(m, n, n, F, 0, P, 0, A);
  } else {
    memcpy(A, F, sizeof(double) * (size_t)m * n);
  }

  /* the measure: the singular values above max(rtol s_1, floor) */
  if ((st = drm_svd(m, n, A, U, s, V, sw, nsw)) != DRM_OK) return st;
  t = rtol * s[0] > floor ? rtol * s[0] : floor;
  r = banded_rank(pm, s, t);
  if (r < 0) return DRM_ERR_RANK_CHANGE;
  for (i = 0; i < r; ++i) w *= s[i];
  if (r == 0) w = 0.0;
  if (!isfinite(w)) return DRM_ERR_OVERFLOW;
  if ((st = drm_ellipsoid_volume(r, s, &vol)) != DRM_OK) return st;
  if (out != NULL) {
    out->rank = r;
    out->measure = w;
    out->volume = vol;
  }

  /* Xbar = sum_i (w / s_i) u_i v_i^T, w / s_i as the product of the other values (no 0 / 0) */
  memset(Ab, 0, sizeof(double) * (size_t)m * n);
  for (c = 0; c < r; ++c) {
    double wc = 1.0;
    for (i = 0; i < r; ++i)
      if (i != c) wc *= s[i];
    for (j = 0; j < n; ++j)
      for (i = 0; i < m; ++i) Ab[i + (size_t)j * m] += wc * U[i + (size_t)c * m] * V[j + (size_t)c * n];
  }
  memset(Jnb, 0, sizeof(double) * (size_t)k * n);
  if (proj) {
    /* Fbar = Xbar P; Gbar = -(G+)^T (F^T Fbar + Xbar^T X) = -((F G+)^T Fbar + (Xbar G+)^T X) */
    mul(m, n, n, Ab, 0, P, 0, Fb);
    mul(m, n, k, F, 0, Gp, 0, C1);  /* (m x k) */
    mul(m, n, k, Ab, 0, Gp, 0, C2); /* (m x k) */
    for (j = 0; j < n; ++j)
      for (i = 0; i < k; ++i) {
        double v = 0.0;
        for (c = 0; c < m; ++c) v += C1[c + (size_t)i * m] * Fb[c + (size_t)j * m] + C2[c + (size_t)i * m] * A[c + (size_t)j * m];
        Jnb[i + (size_t)j * k] = -v;
      }
  } else {
    memcpy(Fb, Ab, sizeof(double) * (size_t)m * n);
  }
  memset(Mb, 0, sizeof(double) * (size_t)n * n);
  if (dyn) {
    /* through M^-1: Jbar = Fbar M^-1, Gbar M^-1; Mbar = -(F^T Jjbar + G^T Jnbar), symmetrised */
    if ((st = right_solve(n, m, L, Fb, Jjb, X)) != DRM_OK) return st;
    mul(n, m, n, F, 1, Jjb, 0, Mb);
    if (proj) {
      memcpy(T, Jnb, sizeof(double) * (size_t)k * n);
      if ((st = right_solve(n, k, L, T, Jnb, X)) != DRM_OK) return st;
      mul(n, k, n, G, 1, Jnb, 0, T);
      for (i = 0; i < n * n; ++i) Mb[i] += T[i];
    }
    for (j = 0; j < n; ++j)
      for (i = 0; i <= j; ++i) {
        double v = -0.5 * (Mb[i + (size_t)j * n] + Mb[j + (size_t)i * n]);
        Mb[i + (size_t)j * n] = Mb[j + (size_t)i * n] = v;
      }
  } else {
    memcpy(Jjb, Fb, sizeof(double) * (size_t)m * n);
  }
  if (!drm__all_finite((size_t)m * n, Jjb) || !drm__all_finite((size_t)k * n, Jnb) ||
      !drm__all_finite((size_t)n * n, Mb))
    return DRM_ERR_OVERFLOW;
  if (Jjbar != NULL) memcpy(Jjbar, Jjb, sizeof(double) * (size_t)m * n);
  if (Jnbar != NULL && proj) memcpy(Jnbar, Jnb, sizeof(double) * (size_t)k * n);
  if (Mbar != NULL) memcpy(Mbar, Mb, sizeof(double) * (size_t)n * n);
  return DRM_OK;
}

/* ---- the gradient along q ------------------------------------------------------------------- */

size_t drm_gradient_work_size(const drm_model *model, const drm_map_spec *spec) {
  int n, m, k;
  size_t nn, rows, meas;
  if (model == NULL || spec == NULL || !drm__dim_ok(model->nv) || !drm__spec_ok(model, spec)) return 0;
  n = model->nv;
  m = spec->m;
  k = spec->k;
  nn = (size_t)n * n;
  rows = 6 * (size_t)model->npoints;
  meas = max2(max2(drm_drme_work_size(n, m, k), drm_rme_work_size(n, m, k)), max2(drm_dme_work_size(n, m), drm_ellipsoid_work_size(m, n)));
  /* M, Mbar, dM; J, Jbar, dJ; Jj, Jn, Jjbar, Jnbar; v, qh; the measure's matrix, its singular values */
  return 3 * nn + 3 * rows * n + 2 * (size_t)m * n + 2 * (size_t)k * n + 2 * (size_t)n + (size_t)m * n + 6 +
         max2(drm_measure_adjoint_work_size(n, m, k), meas);
}

/* M (n x n) and every point's J (6 npoints x n) at q: the combined kernel where there is one */
static int mass_jacobians(const drm_model *model, drm_data *wk, const double *q, double *M, double *J) {
  const double *in[1];
  double *out[2];
  int kMJ = drm_find_kernel(model, DRM_KERNEL_MASS_JACOBIANS, -1), st;
  in[0] = q;
  out[0] = M;
  out[1] = J;
  if (kMJ >= 0) return drm_kernel_eval(model, wk, kMJ, in, out);
  {
    int kM = drm_find_kernel(model, DRM_KERNEL_MASS_MATRIX, -1), kJ = drm_find_kernel(model, DRM_KERNEL_JACOBIANS, -1);
    if (kM < 0 || kJ < 0) return DRM_ERR_NOT_FOUND;
    if ((st = drm_kernel_eval(model, wk, kM, in, out)) != DRM_OK) return st;
    out[0] = J;
    return drm_kernel_eval(model, wk, kJ, in, out);
  }
}

/* the task rows of two points out of J (6 npoints x n): Jj (m x n), Jn (k x n) */
static void task_rows(const drm_model *model, const drm_map_spec *spec, const double *J, double *Jj, double *Jn) {
  int n = model->nv, i, c;
  size_t rows = 6 * (size_t)model->npoints;
  for (c = 0; c < n; ++c) {
    for (i = 0; i < spec->m; ++i) Jj[i + (size_t)c * spec->m] = J[6 * (size_t)spec->point_j + spec->rows_j[i] + c * rows];
    for (i = 0; i < spec->k; ++i) Jn[i + (size_t)c * spec->k] = J[6 * (size_t)spec->point_n + spec->rows_n[i] + c * rows];
  }
}

/* the measure alone at q, as a user of the public calls computes it (the CENTRAL method's) */
static int measure_at(const drm_model *model, drm_data *wk, const drm_map_spec *spec, int kind, const double *q,
                      double *M, double *J, double *Jj, double *Jn, double *X, double *s, drm_ellipsoid *e,
                      double *work, size_t nwork) {
  int n = model->nv, m = spec->m, k = spec->k, st;
  if ((st = mass_jacobians(model, wk, q, M, J)) != DRM_OK) return st;
  task_rows(model, spec, J, Jj, Jn);
  if (kind == DRM_MEASURE_DMM)
    st = drm_dme_matrix(n, m, M, Jj, X, work, nwork);
  else if (kind == DRM_MEASURE_RMM)
    st = drm_rme_matrix(n, m, k, Jj, Jn, spec->rtol, X, NULL, work, nwork);
  else
    st = drm_drme_matrix(n, m, k, M, Jj, Jn, NULL, NULL, NULL, spec->rtol, X, NULL, NULL, work, nwork);
  if (st != DRM_OK) return st;
  return drm_ellipsoid_analyze(m, n, X, spec->rtol, s, NULL, e, work, nwork);
}

int drm_measure_gradient(const drm_model *model, drm_data *wk, const drm_map_spec *spec, int kind, int method,
                         const double *q, double *grad, double *grad_volume, drm_ellipsoid *out, double *work,
                         size_t nwork) {
  int n, m, k, i, c, st, kAdj, kDir;
  size_t nn, rows;
  double *M, *Mb, *dM, *J, *Jb, *dJ, *Jj, *Jn, *Jjb, *Jnb, *v, *qh, *X, *s, *sw, scale;
  size_t nsw;
  drm_ellipsoid e;
  if (model == NULL || wk == NULL || spec == NULL || q == NULL || grad == NULL || work == NULL) return DRM_ERR_NULL;
  if (!drm__dim_ok(model->nv) || !drm__spec_ok(model, spec)) return DRM_ERR_DIM;
  if (kind != DRM_MEASURE_DMM && kind != DRM_MEASURE_RMM && kind != DRM_MEASURE_DRMM) return DRM_ERR_DOMAIN;
  if (method < DRM_GRADIENT_AUTO || method > DRM_GRADIENT_CENTRAL) return DRM_ERR_DOMAIN;
  if (!drm__rtol_ok(spec->rtol)) return DRM_ERR_DOMAIN;
  if (nwork < drm_gradient_work_size(model, spec)) return DRM_ERR_WORKSPACE;
  n = model->nv;
  m = spec->m;
  k = spec->k;
  if (!drm__all_finite((size_t)n, q)) return DRM_ERR_NONFINITE;
  kAdj = drm_find_kernel(model, DRM_KERNEL_MASS_JACOBIANS_ADJ, -1);
  kDir = drm_find_kernel(model, DRM_KERNEL_MASS_JACOBIANS_DIR, -1);
  if (method == DRM_GRADIENT_AUTO) method = kAdj >= 0 ? DRM_GRADIENT_REVERSE : DRM_GRADIENT_FORWARD;
  if ((method == DRM_GRADIENT_REVERSE && kAdj < 0) || (method == DRM_GRADIENT_FORWARD && kDir < 0))
    return DRM_ERR_NOT_FOUND;
  nn = (size_t)n * n;
  rows = 6 * (size_t)model->npoints;
  M = work;
  Mb = M + nn;
  dM = Mb + nn;
  J = dM + nn;
  Jb = J + rows * n;
  dJ = Jb + rows * n;
  Jj = dJ + rows * n;
  Jn = Jj + (size_t)m * n;
  Jjb = Jn + (size_t)k * n;
  Jnb = Jjb + (size_t)m * n;
  v = Jnb + (size_t)k * n;
  qh = v + n;
  X = qh + n;
  s = X + (size_t)m * n;
  sw = s + 6;
  nsw = nwork - (size_t)(sw - work);

  if (method == DRM_GRADIENT_CENTRAL) {
    drm_ellipsoid ep, em;
    if ((st = measure_at(model, wk, spec, kind, q, M, J, Jj, Jn, X, s, &e, sw, nsw)) != DRM_OK) return st;
    memcpy(qh, q, sizeof(double) * (size_t)n);
    for (c = 0; c < n; ++c) {
      qh[c] = q[c] + FD_STEP;
      if ((st = measure_at(model, wk, spec, kind, qh, M, J, Jj, Jn, X, s, &ep, sw, nsw)) != DRM_OK) return st;
      qh[c] = q[c] - FD_STEP;
      if ((st = measure_at(model, wk, spec, kind, qh, M, J, Jj, Jn, X, s, &em, sw, nsw)) != DRM_OK) return st;
      qh[c] = q[c];
      grad[c] = (ep.measure - em.measure) / (2.0 * FD_STEP);
    }
  } else {
    if ((st = mass_jacobians(model, wk, q, M, J)) != DRM_OK) return st;
    task_rows(model, spec, J, Jj, Jn);
    st = drm_measure_adjoint(kind, n, m, k, M, Jj, Jn, spec->rtol, Mb, Jjb, Jnb, &e, sw, nsw);
    if (st != DRM_OK) return st;
    /* the partials of the two points' rows, scattered into every point's J (added: j may be n) */
    memset(Jb, 0, sizeof(double) * rows * n);
    for (c = 0; c < n; ++c) {
      for (i = 0; i < m; ++i) Jb[6 * (size_t)spec->point_j + spec->rows_j[i] + c * rows] += Jjb[i + (size_t)c * m];
      if (kind != DRM_MEASURE_DMM)
        for (i = 0; i < k; ++i) Jb[6 * (size_t)spec->point_n + spec->rows_n[i] + c * rows] += Jnb[i + (size_t)c * k];
    }
    if (method == DRM_GRADIENT_REVERSE) {
      const double *in[3];
      double *o[1];
      in[0] = q;
      in[1] = Mb;
      in[2] = Jb;
      o[0] = grad;
      if ((st = drm_kernel_eval(model, wk, kAdj, in, o)) != DRM_OK) return st;
    } else {
      const double *in[2];
      double *o[2];
      size_t x;
      in[0] = q;
      in[1] = v;
      o[0] = dM;
      o[1] = dJ;
      memset(v, 0, sizeof(double) * (size_t)n);
      for (c = 0; c < n; ++c) {
        double g = 0.0;
        v[c] = 1.0;
        if ((st = drm_kernel_eval(model, wk, kDir, in, o)) != DRM_OK) return st;
        v[c] = 0.0;
        for (x = 0; x < nn; ++x) g += Mb[x] * dM[x];
        for (x = 0; x < rows * n; ++x) g += Jb[x] * dJ[x];
        grad[c] = g;
      }
    }
  }
  if (!drm__all_finite((size_t)n, grad)) return DRM_ERR_OVERFLOW;
  /* volume = c_r w, c_r the unit r-ball's volume: its gradient is c_r grad w at a constant rank */
  scale = e.measure > 0.0 ? e.volume / e.measure : 0.0;
  if (grad_volume != NULL) {
    for (c = 0; c < n; ++c) grad_volume[c] = scale * grad[c];
    if (!drm__all_finite((size_t)n, grad_volume)) return DRM_ERR_OVERFLOW;
  }
  if (out != NULL) *out = e;
  return DRM_OK;
}
