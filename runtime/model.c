/* model.c: evaluating a model's kernels, CasADi's or the loops' (tree-backed), with caller-owned
 * workspace. */
#include <stdint.h>
#include <string.h>

#include "drm_model.h"
#include "status.h"
#include "internal.h"
#include "tree.h"

#define ALIGN 16u

/* no kernel needs more work entries than this: 4 blocks of at most SIZE_MAX / 64 bytes each */
#define MAX_ENTRIES ((drm_int)(SIZE_MAX / 64u / sizeof(double)))

static size_t round_up(size_t x) { return (x + (ALIGN - 1u)) & ~(size_t)(ALIGN - 1u); }

static int model_ok(const drm_model *m) {
  return m != NULL && m->kernels != NULL && m->nv > 0 && m->nv <= DRM_MAX_DIM && m->nkernels > 0 &&
         m->npoints >= 0;
}

/* the work query of a kernel the loops evaluate (eval and work NULL, drm_model.h): its kind's own
 * arguments and the loops' work, once the entry and the tables are found to be this model's;
 * nonzero for a broken one, as a CasADi query's */
static int loops_work(const drm_model *m, const drm_kernel *kr, drm_int *a, drm_int *r, drm_int *iw, drm_int *w) {
  const drm_model_loops *L = m->loops;
  int n_in, n_out;
  size_t nw;
  if (L == NULL || drm_tree_kernel_arity(kr->kind, &n_in, &n_out) != DRM_OK || kr->n_in != n_in ||
      kr->n_out != n_out)
    return 1;
  /* 0 for a tree or point table the loops refuse */
  nw = drm_tree_kernel_work_size(L->tree, L->points, L->coupling);
  if (nw == 0 || L->points->npoints != m->npoints) return 1;
  if (L->coupling != NULL ? drm_tree_coupling_check(L->tree, L->coupling) != DRM_OK || L->coupling->nv != m->nv
                          : L->tree->nv != m->nv)
    return 1;
  if ((kr->kind == DRM_KERNEL_JACOBIAN || kr->kind == DRM_KERNEL_JACOBIAN_DOT_QDOT) &&
      (kr->point < 0 || kr->point >= m->npoints))
    return 1;
  if (nw > (size_t)MAX_ENTRIES) return 1;
  *a = n_in, *r = n_out, *iw = 0, *w = (drm_int)nw;
  return 0;
}

/* kernel kr's work query: CasADi's, or the loops'; nonzero for a broken entry (one of eval and work
 * NULL, or both without the loops' tables) */
static int kernel_work(const drm_model *m, const drm_kernel *kr, drm_int *a, drm_int *r, drm_int *iw, drm_int *w) {
  if (kr->eval != NULL && kr->work != NULL) return kr->work(a, r, iw, w);
  if (kr->eval == NULL && kr->work == NULL) return loops_work(m, kr, a, r, iw, w);
  return 1;
}

/* one evaluation on wk's arg and res, set up for kernel kr: CasADi's (nonzero: DRM_ERR_KERNEL) or
 * the loops' (their status) */
static int kernel_call(const drm_model *m, const drm_kernel *kr, drm_data *wk) {
  if (kr->eval != NULL) return kr->eval(wk->arg, wk->res, wk->iw, wk->w, 0) != 0 ? DRM_ERR_KERNEL : DRM_OK;
  return drm_tree_kernel(m->loops->tree, m->loops->points, m->loops->coupling, kr->kind, kr->point, wk->arg,
                         wk->res, wk->w, wk->sz_w);
}

/* the largest work sizes over every kernel of the model */
static int max_work(const drm_model *m, size_t *arg, size_t *res, size_t *iw, size_t *w) {
  int k;
  *arg = *res = *iw = *w = 0;
  for (k = 0; k < m->nkernels; ++k) {
    drm_int a = 0, r = 0, i = 0, x = 0;
    const drm_kernel *kr = &m->kernels[k];
    if (kernel_work(m, kr, &a, &r, &i, &x) != 0) return DRM_ERR_KERNEL;
    if (a < 0 || r < 0 || i < 0 || x < 0) return DRM_ERR_KERNEL;
    /* a table claiming more than this is broken; the byte count below must not wrap */
    if (a > MAX_ENTRIES || r > MAX_ENTRIES || i > MAX_ENTRIES || x > MAX_ENTRIES) return DRM_ERR_KERNEL;
    /* sz_arg can exceed n_in: size from the work query, never from n_in */
    if ((size_t)a > *arg) *arg = (size_t)a;
    if ((size_t)r > *res) *res = (size_t)r;
    if ((size_t)i > *iw) *iw = (size_t)i;
    if ((size_t)x > *w) *w = (size_t)x;
  }
  return DRM_OK;
}

/* the buffer's bytes: the four blocks, each rounded up to ALIGN, and ALIGN of slack for the start */
static size_t data_bytes(size_t a, size_t r, size_t i, size_t w) {
  return ALIGN + round_up(a * sizeof(double *)) + round_up(r * sizeof(double *)) + round_up(i * sizeof(drm_int)) +
         round_up(w * sizeof(double)) + ALIGN;
}

size_t drm_data_work_size(const drm_model *m) {
  size_t a, r, i, w;
  if (!model_ok(m) || max_work(m, &a, &r, &i, &w) != DRM_OK) return 0;
  return (data_bytes(a, r, i, w) + sizeof(double) - 1u) / sizeof(double);
}

int drm_data_init(drm_data *wk, const drm_model *m, double *work, size_t nwork) {
  size_t a, r, i, w;
  unsigned char *p;
  int st;
  if (wk == NULL || m == NULL || work == NULL) return DRM_ERR_NULL;
  if (!model_ok(m)) return DRM_ERR_DIM;
  st = max_work(m, &a, &r, &i, &w);
  if (st != DRM_OK) return st;
  if (nwork < drm_data_work_size(m)) return DRM_ERR_WORKSPACE;
  p = (unsigned char *)work;
  p += (ALIGN - ((uintptr_t)p % ALIGN)) % ALIGN;
  wk->arg = (const double **)(void *)p;
  p += round_up(a * sizeof(double *));
  wk->res = (double **)(void *)p;
  p += round_up(r * sizeof(double *));
  wk->iw = (drm_int *)(void *)p;
  p += round_up(i * sizeof(drm_int));
  wk->w = (double *)(void *)p;
  wk->sz_arg = a;
  wk->sz_res = r;
  wk->sz_iw = i;
  wk->sz_w = w;
  return DRM_OK;
}

int drm_find_kernel(const drm_model *m, int kind, int point) {
  int k;
  if (m == NULL) return DRM_ERR_NULL;
  if (!model_ok(m)) return DRM_ERR_DIM;
  for (k = 0; k < m->nkernels; ++k) {
    if (m->kernels[k].kind == kind && m->kernels[k].point == point) return k;
  }
  return DRM_ERR_NOT_FOUND;
}

int drm_find_point(const drm_model *m, const char *name) {
  int i;
  if (m == NULL || name == NULL) return DRM_ERR_NULL;
  if (!model_ok(m) || (m->npoints > 0 && m->point_names == NULL)) return DRM_ERR_DIM;
  for (i = 0; i < m->npoints; ++i) {
    if (m->point_names[i] != NULL && strcmp(m->point_names[i], name) == 0) return i;
  }
  return DRM_ERR_NOT_FOUND;
}

/* the length of output i of kernel kr, as drm_model.h documents; 0 if unknown */
static size_t out_count(const drm_model *m, const drm_kernel *kr, int i) {
  size_t nv = (size_t)m->nv, np = (size_t)m->npoints, nc = kr->point > 0 ? (size_t)kr->point : 0;
  int kind = kr->kind;
  switch (kind) {
  case DRM_KERNEL_MASS_MATRIX: return i == 0 ? nv * nv : 0;
  case DRM_KERNEL_BIAS:
  case DRM_KERNEL_GRAVITY: return i == 0 ? nv : 0;
  case DRM_KERNEL_POINT_POSITIONS: return i == 0 ? 3 * np : 0;
  case DRM_KERNEL_LINK_POSES: return i == 0 ? 12 * nv : 0;
  case DRM_KERNEL_COM:
  case DRM_KERNEL_COM_JACOBIAN_DOT_QDOT: return i == 0 ? 3 : 0;
  case DRM_KERNEL_COM_JACOBIAN: return i == 0 ? 3 * nv : 0;
  case DRM_KERNEL_JACOBIAN: return i == 0 ? 6 * nv : 0;
  case DRM_KERNEL_JACOBIAN_DOT_QDOT: return i == 0 ? 6 : 0;
  case DRM_KERNEL_DYNAMICS: return i == 0 ? nv * nv : (i == 1 || i == 2) ? nv : i == 3 ? 6 * np * nv : 0;
  case DRM_KERNEL_MASS_JACOBIANS: return i == 0 ? nv * nv : i == 1 ? 6 * np * nv : 0;
  case DRM_KERNEL_JACOBIANS: return i == 0 ? 6 * np * nv : 0;
  case DRM_KERNEL_MASS_BIAS_GRAVITY: return i == 0 ? nv * nv : i == 1 || i == 2 ? nv : 0;
  case DRM_KERNEL_CONTACT_DYNAMICS:
    return i == 0 ? nv * nv : i == 1 || i == 2 ? nv : i == 3 ? 3 * nc : i == 4 ? 3 * nc * nv : 0;
  case DRM_KERNEL_MASS_JACOBIANS_DIR: return i == 0 ? nv * nv : i == 1 ? 6 * np * nv : 0;
  case DRM_KERNEL_MASS_JACOBIANS_ADJ: return i == 0 ? nv : 0;
  default: return 0;
  }
}

/* the length of input i of kernel kr: (nv) but for the adjoint kernel's weights */
static size_t in_count(const drm_model *m, const drm_kernel *kr, int i) {
  size_t nv = (size_t)m->nv, np = (size_t)m->npoints;
  if (kr->kind == DRM_KERNEL_MASS_JACOBIANS_ADJ) return i == 0 ? nv : i == 1 ? nv * nv : 6 * np * nv;
  return nv;
}

/* the checks of a kernel call that do not depend on the inputs' values; *a and *r: the kernel's
 * sz_arg and sz_res */
static int eval_setup(const drm_model *m, const drm_data *wk, int k, drm_int *a, drm_int *r) {
  const drm_kernel *kr;
  drm_int iw = 0, w = 0;
  if (!model_ok(m)) return DRM_ERR_DIM;
  if (k < 0 || k >= m->nkernels) return DRM_ERR_NOT_FOUND;
  kr = &m->kernels[k];
  *a = *r = 0;
  if (kernel_work(m, kr, a, r, &iw, &w) != 0) return DRM_ERR_KERNEL;
  if (*a < kr->n_in || *r < kr->n_out) return DRM_ERR_KERNEL;
  if ((size_t)*a > wk->sz_arg || (size_t)*r > wk->sz_res || (size_t)iw > wk->sz_iw || (size_t)w > wk->sz_w)
    return DRM_ERR_WORKSPACE;
  if (wk->arg == NULL || wk->res == NULL || (iw > 0 && wk->iw == NULL) || (w > 0 && wk->w == NULL))
    return DRM_ERR_NULL;
  return DRM_OK;
}

/* one evaluation of kernel kr at in[i] + c in_count(i), into out[i] + c out_count(i); checked by
 * eval_setup */
static int eval_at(const drm_model *m, drm_data *wk, const drm_kernel *kr, drm_int a, drm_int r,
                   const double *const *in, double *const *out, size_t c) {
  drm_int i;
  int st;
  for (i = 0; i < kr->n_in; ++i)
    if (!drm__all_finite(in_count(m, kr, (int)i), in[i] + c * in_count(m, kr, (int)i))) return DRM_ERR_NONFINITE;
  for (i = 0; i < a; ++i) wk->arg[i] = i < kr->n_in ? in[i] + c * in_count(m, kr, (int)i) : NULL;
  for (i = 0; i < r; ++i) wk->res[i] = i < kr->n_out ? out[i] + c * out_count(m, kr, (int)i) : NULL;
  if ((st = kernel_call(m, kr, wk)) != DRM_OK) return st;
  /* finite q can still give Inf or NaN (sin of q1 + q2 when the sum overflows): say so */
  for (i = 0; i < kr->n_out; ++i)
    if (!drm__all_finite(out_count(m, kr, (int)i), wk->res[i])) return DRM_ERR_OVERFLOW;
  return DRM_OK;
}

int drm_kernel_eval(const drm_model *m, drm_data *wk, int k, const double *const *in, double *const *out) {
  drm_int a, r, i;
  int st;
  if (m == NULL || wk == NULL || in == NULL || out == NULL) return DRM_ERR_NULL;
  if ((st = eval_setup(m, wk, k, &a, &r)) != DRM_OK) return st;
  for (i = 0; i < m->kernels[k].n_in; ++i)
    if (in[i] == NULL) return DRM_ERR_NULL;
  for (i = 0; i < m->kernels[k].n_out; ++i)
    if (out[i] == NULL) return DRM_ERR_NULL;
  return eval_at(m, wk, &m->kernels[k], a, r, in, out, 0);
}

int drm__kernel_prepare(const drm_model *m, const drm_data *wk, int k, drm_int *a, drm_int *r) {
  if (m == NULL || wk == NULL) return DRM_ERR_NULL;
  return eval_setup(m, wk, k, a, r);
}

int drm__kernel_run(const drm_model *m, drm_data *wk, int k, drm_int a, drm_int r, const double *const *in,
                    double *const *out) {
  return eval_at(m, wk, &m->kernels[k], a, r, in, out, 0);
}

size_t drm_kernel_out_count(const drm_model *m, int k, int i) {
  if (m == NULL || !model_ok(m) || k < 0 || k >= m->nkernels || i < 0 || i >= m->kernels[k].n_out) return 0;
  return out_count(m, &m->kernels[k], i);
}

int drm_kernel_eval_batch(const drm_model *m, drm_data *wk, int k, int count, const double *const *in,
                          double *const *out, int *failed_at) {
  const drm_kernel *kr;
  drm_int a, r, i, j;
  size_t c;
  int st;
  if (failed_at != NULL) *failed_at = -1;
  if (m == NULL || wk == NULL || in == NULL || out == NULL) return DRM_ERR_NULL;
  if ((st = eval_setup(m, wk, k, &a, &r)) != DRM_OK) return st;
  if (count < 0) return DRM_ERR_DIM;
  kr = &m->kernels[k];
  for (i = 0; i < kr->n_in; ++i)
    if (in[i] == NULL) return DRM_ERR_NULL;
  for (i = 0; i < kr->n_out; ++i) {
    if (out[i] == NULL) return DRM_ERR_NULL;
    /* a kind whose output sizes the runtime does not know cannot be laid out in blocks */
    if (out_count(m, kr, (int)i) == 0) return DRM_ERR_KERNEL;
  }
  /* no output block may overlap an input or another output (the buffers span count blocks) */
  for (i = 0; i < kr->n_out; ++i) {
    size_t ni = (size_t)count * out_count(m, kr, (int)i) * sizeof(double);
    for (j = 0; j < kr->n_in; ++j)
      if (drm__overlap(out[i], ni, in[j], (size_t)count * in_count(m, kr, (int)j) * sizeof(double)))
        return DRM_ERR_OVERLAP;
    for (j = 0; j < i; ++j)
      if (drm__overlap(out[i], ni, out[j], (size_t)count * out_count(m, kr, (int)j) * sizeof(double)))
        return DRM_ERR_OVERLAP;
  }
  for (c = 0; c < (size_t)count; ++c) {
    if ((st = eval_at(m, wk, kr, a, r, in, out, c)) != DRM_OK) {
      if (failed_at != NULL) *failed_at = (int)c;
      return st;
    }
  }
  return DRM_OK;
}
