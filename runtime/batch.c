/* batch.c: the linear algebra and the measures over a batch of count problems of one size, in
 * one loop, on row-major (C-order) matrices as numpy holds them (status.h, "batches"). Each
 * problem is transposed into column-major scratch, solved by the column-major function, and its
 * results transposed back: the same arithmetic, so the same bits, as one call of that function. */
#include <math.h>
#include <string.h>

#include "linalg.h"
#include "measures.h"
#include "internal.h"

/* dst (r x c, column-major) = src (r x c, row-major) */
static void from_rows(int r, int c, const double *src, double *dst) {
  int i, j;
  for (i = 0; i < r; ++i)
    for (j = 0; j < c; ++j) dst[i + (size_t)j * r] = src[(size_t)i * c + j];
}

/* dst (r x c, row-major) = src (r x c, column-major) */
static void to_rows(int r, int c, const double *src, double *dst) {
  int i, j;
  for (i = 0; i < r; ++i)
    for (j = 0; j < c; ++j) dst[(size_t)i * c + j] = src[i + (size_t)j * r];
}

#define DBL_BYTES (sizeof(double))

/* up to 8 buffers (pointer, bytes); NULL ones are skipped: does any pair overlap? */
static int any_overlap(int n, const void *const *p, const size_t *nb) {
  int i, j;
  for (i = 0; i < n; ++i)
    for (j = 0; j < i; ++j)
      if (p[i] != NULL && p[j] != NULL && drm__overlap(p[i], nb[i], p[j], nb[j])) return 1;
  return 0;
}

/* a problem's outputs may not overlap the batch's inputs or each other: the outputs are the first
 * nout of the n buffers (inputs may overlap inputs) */
static int outputs_overlap(int nout, int n, const void *const *p, const size_t *nb) {
  int i, j;
  if (any_overlap(nout, p, nb)) return 1;
  for (i = 0; i < nout; ++i)
    for (j = nout; j < n; ++j)
      if (p[i] != NULL && p[j] != NULL && drm__overlap(p[i], nb[i], p[j], nb[j])) return 1;
  return 0;
}

static void set_failed(int *failed_at, int c) {
  if (failed_at != NULL) *failed_at = c;
}

/* M (n x n, row-major): symmetric to 1e-12 of its largest entry, as bindings/core/model.py promised */
static int symmetric(int n, const double *M) {
  int i, j;
  double amax = 0.0;
  for (i = 0; i < n * n; ++i) amax = fmax(amax, fabs(M[i]));
  for (i = 0; i < n; ++i)
    for (j = 0; j < i; ++j)
      if (!(fabs(M[(size_t)i * n + j] - M[(size_t)j * n + i]) <= 1e-12 * amax)) return 0;
  return 1;
}

/* ---- linear algebra ------------------------------------------------------------------------ */

size_t drm_svd_batch_work_size(int m, int n) {
  size_t p = (size_t)(m < n ? m : n);
  if (!drm__dim_ok(m) || !drm__dim_ok(n)) return 0;
  return (size_t)m * n + (size_t)m * p + (size_t)n * p + drm_svd_work_size(m, n);
}

int drm_svd_batch(int m, int n, int count, const double *A, double *U, double *s, double *V, int *failed_at,
                  double *work, size_t nwork) {
  int p, c, st;
  size_t mn, mp, np;
  double *Ac, *Uc, *Vc;
  const void *buf[4];
  size_t nb[4];
  if (failed_at != NULL) *failed_at = -1;
  if (A == NULL || U == NULL || s == NULL || V == NULL || work == NULL) return DRM_ERR_NULL;
  if (!drm__dim_ok(m) || !drm__dim_ok(n) || count < 0) return DRM_ERR_DIM;
  if (nwork < drm_svd_batch_work_size(m, n)) return DRM_ERR_WORKSPACE;
  p = m < n ? m : n;
  mn = (size_t)m * n;
  mp = (size_t)m * p;
  np = (size_t)n * p;
  buf[0] = U, nb[0] = count * mp * DBL_BYTES;
  buf[1] = s, nb[1] = count * (size_t)p * DBL_BYTES;
  buf[2] = V, nb[2] = count * np * DBL_BYTES;
  buf[3] = A, nb[3] = count * mn * DBL_BYTES;
  if (outputs_overlap(3, 4, buf, nb)) return DRM_ERR_OVERLAP;
  Ac = work;
  Uc = Ac + mn;
  Vc = Uc + mp;
  for (c = 0; c < count; ++c) {
    from_rows(m, n, A + c * mn, Ac);
    st = drm_svd(m, n, Ac, Uc, s + (size_t)c * p, Vc, Vc + np, nwork - (mn + mp + np));
    if (st != DRM_OK) {
      set_failed(failed_at, c);
      return st;
    }
    to_rows(m, p, Uc, U + c * mp);
    to_rows(n, p, Vc, V + c * np);
  }
  return DRM_OK;
}

size_t drm_pinv_batch_work_size(int m, int n) {
  if (!drm__dim_ok(m) || !drm__dim_ok(n)) return 0;
  return 2 * (size_t)m * n + drm_pinv_work_size(m, n);
}

int drm_pinv_batch(int m, int n, int count, const double *A, double rtol, double *Aplus, int *rank, int *failed_at,
                   double *work, size_t nwork) {
  int c, st;
  size_t mn;
  double *Ac, *Pc;
  const void *buf[3];
  size_t nb[3];
  if (failed_at != NULL) *failed_at = -1;
  if (A == NULL || Aplus == NULL || work == NULL) return DRM_ERR_NULL;
  if (!drm__dim_ok(m) || !drm__dim_ok(n) || count < 0) return DRM_ERR_DIM;
  if (!drm__rtol_ok(rtol)) return DRM_ERR_DOMAIN;
  if (nwork < drm_pinv_batch_work_size(m, n)) return DRM_ERR_WORKSPACE;
  mn = (size_t)m * n;
  buf[0] = Aplus, nb[0] = count * mn * DBL_BYTES;
  buf[1] = rank, nb[1] = (size_t)count * sizeof(int);
  buf[2] = A, nb[2] = count * mn * DBL_BYTES;
  if (outputs_overlap(2, 3, buf, nb)) return DRM_ERR_OVERLAP;
  Ac = work;
  Pc = Ac + mn;
  for (c = 0; c < count; ++c) {
    from_rows(m, n, A + c * mn, Ac);
    st = drm_pinv(m, n, Ac, rtol, Pc, rank != NULL ? rank + c : NULL, Pc + mn, nwork - 2 * mn);
    if (st != DRM_OK) {
      set_failed(failed_at, c);
      return st;
    }
    to_rows(n, m, Pc, Aplus + c * mn);
  }
  return DRM_OK;
}

size_t drm_nullspace_projector_batch_work_size(int k, int n) {
  if (!drm__dim_ok(k) || !drm__dim_ok(n)) return 0;
  return (size_t)k * n + (size_t)n * n + drm_nullspace_projector_work_size(k, n);
}

int drm_nullspace_projector_batch(int k, int n, int count, const double *Bm, double rtol, double *P, int *rank,
                                  int *failed_at, double *work, size_t nwork) {
  int c, st;
  size_t kn, nn;
  double *Bc, *Pc;
  const void *buf[3];
  size_t nb[3];
  if (failed_at != NULL) *failed_at = -1;
  if (Bm == NULL || P == NULL || work == NULL) return DRM_ERR_NULL;
  if (!drm__dim_ok(k) || !drm__dim_ok(n) || count < 0) return DRM_ERR_DIM;
  if (!drm__rtol_ok(rtol)) return DRM_ERR_DOMAIN;
  if (nwork < drm_nullspace_projector_batch_work_size(k, n)) return DRM_ERR_WORKSPACE;
  kn = (size_t)k * n;
  nn = (size_t)n * n;
  buf[0] = P, nb[0] = count * nn * DBL_BYTES;
  buf[1] = rank, nb[1] = (size_t)count * sizeof(int);
  buf[2] = Bm, nb[2] = count * kn * DBL_BYTES;
  if (outputs_overlap(2, 3, buf, nb)) return DRM_ERR_OVERLAP;
  Bc = work;
  Pc = Bc + kn;
  for (c = 0; c < count; ++c) {
    from_rows(k, n, Bm + c * kn, Bc);
    st = drm_nullspace_projector(k, n, Bc, rtol, Pc, rank != NULL ? rank + c : NULL, Pc + nn, nwork - kn - nn);
    if (st != DRM_OK) {
      set_failed(failed_at, c);
      return st;
    }
    to_rows(n, n, Pc, P + c * nn);
  }
  return DRM_OK;
}

/* ---- ellipsoids and the measures ----------------------------------------------------------- */

size_t drm_ellipsoid_batch_work_size(int m, int n) {
  size_t p = (size_t)(m < n ? m : n);
  if (!drm__dim_ok(m) || !drm__dim_ok(n)) return 0;
  return (size_t)m * n + (size_t)m * p + drm_ellipsoid_work_size(m, n);
}

/* the ellipsoid of the column-major Ac (m x n) into problem c's s, axes (row-major), out */
static int analyze_into(int m, int n, const double *Ac, double rtol, int c, double *s, double *axes,
                        drm_ellipsoid *out, double *scratch, size_t nscratch) {
  int p = m < n ? m : n, st;
  double *axc = scratch;
  st = drm_ellipsoid_analyze(m, n, Ac, rtol, s + (size_t)c * p, axes != NULL ? axc : NULL,
                             out != NULL ? out + c : NULL, axc + (size_t)m * p, nscratch - (size_t)m * p);
  if (st == DRM_OK && axes != NULL) to_rows(m, p, axc, axes + (size_t)c * m * p);
  return st;
}

int drm_ellipsoid_batch(int m, int n, int count, const double *A, double rtol, double *s, double *axes,
                        drm_ellipsoid *out, int *failed_at, double *work, size_t nwork) {
  int p, c, st;
  size_t mn;
  const void *buf[4];
  size_t nb[4];
  if (failed_at != NULL) *failed_at = -1;
  if (A == NULL || s == NULL || work == NULL) return DRM_ERR_NULL;
  if (!drm__dim_ok(m) || !drm__dim_ok(n) || count < 0) return DRM_ERR_DIM;
  if (!drm__rtol_ok(rtol)) return DRM_ERR_DOMAIN;
  if (nwork < drm_ellipsoid_batch_work_size(m, n)) return DRM_ERR_WORKSPACE;
  p = m < n ? m : n;
  mn = (size_t)m * n;
  buf[0] = s, nb[0] = (size_t)count * p * DBL_BYTES;
  buf[1] = axes, nb[1] = (size_t)count * m * p * DBL_BYTES;
  buf[2] = out, nb[2] = (size_t)count * sizeof(drm_ellipsoid);
  buf[3] = A, nb[3] = count * mn * DBL_BYTES;
  if (outputs_overlap(3, 4, buf, nb)) return DRM_ERR_OVERLAP;
  for (c = 0; c < count; ++c) {
    if (!drm__all_finite(mn, A + c * mn)) st = DRM_ERR_NONFINITE;
    else {
      from_rows(m, n, A + c * mn, work);
      st = analyze_into(m, n, work, rtol, c, s, axes, out, work + mn, nwork - mn);
    }
    if (st != DRM_OK) {
      set_failed(failed_at, c);
      return st;
    }
  }
  return DRM_OK;
}

/* the scratch of a measure's batch: M, Jj, Jn and the matrix, column-major, then the larger of
 * the matrix function's work and the analysis' */
static size_t measure_work(int n, int m, int k, size_t fn_work) {
  size_t an = drm_ellipsoid_batch_work_size(m, n);
  if (fn_work == 0 || an == 0) return 0;
  return (size_t)n * n + (size_t)m * n + (size_t)k * n + (size_t)m * n + (fn_work > an ? fn_work : an);
}

size_t drm_dme_batch_work_size(int n, int m) {
  if (!drm__dim_ok(n) || !drm__dim_ok(m)) return 0;
  return measure_work(n, m, 0, drm_dme_work_size(n, m));
}

int drm_dme_batch(int n, int m, int count, const double *M, const double *Jj, double rtol, double *E, double *s,
                  double *axes, drm_ellipsoid *out, int *failed_at, double *work, size_t nwork) {
  int p, c, st;
  size_t nn, mn;
  double *Mc, *Jc, *Ec, *w;
  const void *buf[6];
  size_t nb[6];
  if (failed_at != NULL) *failed_at = -1;
  if (M == NULL || Jj == NULL || E == NULL || s == NULL || work == NULL) return DRM_ERR_NULL;
  if (!drm__dim_ok(n) || !drm__dim_ok(m) || count < 0) return DRM_ERR_DIM;
  if (!drm__rtol_ok(rtol)) return DRM_ERR_DOMAIN;
  if (nwork < drm_dme_batch_work_size(n, m)) return DRM_ERR_WORKSPACE;
  p = m < n ? m : n;
  nn = (size_t)n * n;
  mn = (size_t)m * n;
  buf[0] = E, nb[0] = count * mn * DBL_BYTES;
  buf[1] = s, nb[1] = (size_t)count * p * DBL_BYTES;
  buf[2] = axes, nb[2] = (size_t)count * m * p * DBL_BYTES;
  buf[3] = out, nb[3] = (size_t)count * sizeof(drm_ellipsoid);
  buf[4] = M, nb[4] = count * nn * DBL_BYTES;
  buf[5] = Jj, nb[5] = count * mn * DBL_BYTES;
  if (outputs_overlap(4, 6, buf, nb)) return DRM_ERR_OVERLAP;
  Mc = work;
  Jc = Mc + nn;
  Ec = Jc + mn;
  w = Ec + mn;
  for (c = 0; c < count; ++c) {
    const double *Mi = M + c * nn, *Ji = Jj + c * mn;
    if (!drm__all_finite(nn, Mi) || !drm__all_finite(mn, Ji)) st = DRM_ERR_NONFINITE;
    else if (!symmetric(n, Mi)) st = DRM_ERR_DOMAIN;
    else {
      from_rows(n, n, Mi, Mc);
      from_rows(m, n, Ji, Jc);
      st = drm_dme_matrix(n, m, Mc, Jc, Ec, w, nwork - (size_t)(w - work));
      if (st == DRM_OK) st = analyze_into(m, n, Ec, rtol, c, s, axes, out, w, nwork - (size_t)(w - work));
      if (st == DRM_OK) to_rows(m, n, Ec, E + c * mn);
    }
    if (st != DRM_OK) {
      set_failed(failed_at, c);
      return st;
    }
  }
  return DRM_OK;
}

size_t drm_rme_batch_work_size(int n, int m, int k) {
  if (!drm__dim_ok(n) || !drm__dim_ok(m) || !drm__dim_ok(k)) return 0;
  return measure_work(n, m, k, drm_rme_work_size(n, m, k));
}

int drm_rme_batch(int n, int m, int k, int count, const double *Jj, const double *Jn, double rtol, double *R,
                  int *rank_n, double *s, double *axes, drm_ellipsoid *out, int *failed_at, double *work,
                  size_t nwork) {
  int p, c, st;
  size_t mn, kn;
  double *Jc, *Nc, *Rc, *w;
  const void *buf[7];
  size_t nb[7];
  if (failed_at != NULL) *failed_at = -1;
  if (Jj == NULL || Jn == NULL || R == NULL || s == NULL || work == NULL) return DRM_ERR_NULL;
  if (!drm__dim_ok(n) || !drm__dim_ok(m) || !drm__dim_ok(k) || count < 0) return DRM_ERR_DIM;
  if (!drm__rtol_ok(rtol)) return DRM_ERR_DOMAIN;
  if (nwork < drm_rme_batch_work_size(n, m, k)) return DRM_ERR_WORKSPACE;
  p = m < n ? m : n;
  mn = (size_t)m * n;
  kn = (size_t)k * n;
  buf[0] = R, nb[0] = count * mn * DBL_BYTES;
  buf[1] = rank_n, nb[1] = (size_t)count * sizeof(int);
  buf[2] = s, nb[2] = (size_t)count * p * DBL_BYTES;
  buf[3] = axes, nb[3] = (size_t)count * m * p * DBL_BYTES;
  buf[4] = out, nb[4] = (size_t)count * sizeof(drm_ellipsoid);
  buf[5] = Jj, nb[5] = count * mn * DBL_BYTES;
  buf[6] = Jn, nb[6] = count * kn * DBL_BYTES;
  if (outputs_overlap(5, 7, buf, nb)) return DRM_ERR_OVERLAP;
  Jc = work + (size_t)n * n;
  Nc = Jc + mn;
  Rc = Nc + kn;
  w = Rc + mn;
  for (c = 0; c < count; ++c) {
    from_rows(m, n, Jj + c * mn, Jc);
    from_rows(k, n, Jn + c * kn, Nc);
    st = drm_rme_matrix(n, m, k, Jc, Nc, rtol, Rc, rank_n != NULL ? rank_n + c : NULL, w,
                        nwork - (size_t)(w - work));
    if (st == DRM_OK) st = analyze_into(m, n, Rc, rtol, c, s, axes, out, w, nwork - (size_t)(w - work));
    if (st != DRM_OK) {
      set_failed(failed_at, c);
      return st;
    }
    to_rows(m, n, Rc, R + c * mn);
  }
  return DRM_OK;
}

size_t drm_drme_batch_work_size(int n, int m, int k) {
  if (!drm__dim_ok(n) || !drm__dim_ok(m) || !drm__dim_ok(k)) return 0;
  return measure_work(n, m, k, drm_drme_work_size(n, m, k));
}

int drm_drme_batch(int n, int m, int k, int count, const double *M, const double *Jj, const double *Jn,
                  const double *jdqd_j, const double *jdqd_n, const double *rnd, double rtol, double *A,
                  double *offset, int *rank_b, double *s, double *axes, drm_ellipsoid *out, int *failed_at,
                  double *work, size_t nwork) {
  int p, c, st;
  size_t nn, mn, kn;
  double *Mc, *Jc, *Nc, *Ac, *w;
  const void *buf[12];
  size_t nb[12];
  if (failed_at != NULL) *failed_at = -1;
  if (M == NULL || Jj == NULL || Jn == NULL || A == NULL || s == NULL || work == NULL) return DRM_ERR_NULL;
  if (offset != NULL && (jdqd_j == NULL || jdqd_n == NULL || rnd == NULL)) return DRM_ERR_NULL;
  if (!drm__dim_ok(n) || !drm__dim_ok(m) || !drm__dim_ok(k) || count < 0) return DRM_ERR_DIM;
  if (!drm__rtol_ok(rtol)) return DRM_ERR_DOMAIN;
  if (nwork < drm_drme_batch_work_size(n, m, k)) return DRM_ERR_WORKSPACE;
  p = m < n ? m : n;
  nn = (size_t)n * n;
  mn = (size_t)m * n;
  kn = (size_t)k * n;
  buf[0] = A, nb[0] = count * mn * DBL_BYTES;
  buf[1] = offset, nb[1] = (size_t)count * m * DBL_BYTES;
  buf[2] = rank_b, nb[2] = (size_t)count * sizeof(int);
  buf[3] = s, nb[3] = (size_t)count * p * DBL_BYTES;
  buf[4] = axes, nb[4] = (size_t)count * m * p * DBL_BYTES;
  buf[5] = out, nb[5] = (size_t)count * sizeof(drm_ellipsoid);
  buf[6] = M, nb[6] = count * nn * DBL_BYTES;
  buf[7] = Jj, nb[7] = count * mn * DBL_BYTES;
  buf[8] = Jn, nb[8] = count * kn * DBL_BYTES;
  /* the offset's inputs matter only with the offset */
  buf[9] = offset != NULL ? jdqd_j : NULL, nb[9] = (size_t)count * m * DBL_BYTES;
  buf[10] = offset != NULL ? jdqd_n : NULL, nb[10] = (size_t)count * k * DBL_BYTES;
  buf[11] = offset != NULL ? rnd : NULL, nb[11] = (size_t)count * k * DBL_BYTES;
  if (outputs_overlap(6, 12, buf, nb)) return DRM_ERR_OVERLAP;
  Mc = work;
  Jc = Mc + nn;
  Nc = Jc + mn;
  Ac = Nc + kn;
  w = Ac + mn;
  for (c = 0; c < count; ++c) {
    const double *Mi = M + c * nn;
    if (!drm__all_finite(nn, Mi) || !drm__all_finite(mn, Jj + c * mn) || !drm__all_finite(kn, Jn + c * kn))
      st = DRM_ERR_NONFINITE;
    else if (!symmetric(n, Mi)) st = DRM_ERR_DOMAIN;
    else {
      from_rows(n, n, Mi, Mc);
      from_rows(m, n, Jj + c * mn, Jc);
      from_rows(k, n, Jn + c * kn, Nc);
      st = drm_drme_matrix(n, m, k, Mc, Jc, Nc, offset != NULL ? jdqd_j + (size_t)c * m : NULL,
                          offset != NULL ? jdqd_n + (size_t)c * k : NULL, offset != NULL ? rnd + (size_t)c * k : NULL,
                          rtol, Ac, offset != NULL ? offset + (size_t)c * m : NULL,
                          rank_b != NULL ? rank_b + c : NULL, w, nwork - (size_t)(w - work));
      if (st == DRM_OK) st = analyze_into(m, n, Ac, rtol, c, s, axes, out, w, nwork - (size_t)(w - work));
      if (st == DRM_OK) to_rows(m, n, Ac, A + c * mn);
    }
    if (st != DRM_OK) {
      set_failed(failed_at, c);
      return st;
    }
  }
  return DRM_OK;
}
