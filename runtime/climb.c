/* climb.c: a kinematic null-space controller that climbs a measure's exact gradient (gradient.c)
 * while holding a task still, with the joint limits respected. climb.h says what a step does. */
#include <math.h>
#include <string.h>

#include "climb.h"
#include "gradient.h"
#include "linalg.h"
#include "map.h"
#include "internal.h"

#define MAX_ITERATIONS 10000000
#define CORRECTIONS 3

static int params_ok(const drm_model *model, const drm_climb_params *p) {
  int i;
  if (p->kind != DRM_MEASURE_DMM && p->kind != DRM_MEASURE_RMM && p->kind != DRM_MEASURE_DRMM) return 0;
  if (p->nheld < 1 || p->nheld > DRM_CLIMB_MAX_HELD) return 0;
  for (i = 0; i < p->nheld; ++i)
    if (p->held_point[i] < 0 || p->held_point[i] >= model->npoints || p->held_row[i] < 0 || p->held_row[i] > 5)
      return 0;
  if (!(isfinite(p->gain) && p->gain > 0.0) || !(isfinite(p->max_step) && p->max_step > 0.0)) return 0;
  if (!(isfinite(p->min_step) && p->min_step >= 0.0) || !(isfinite(p->limit_margin) && p->limit_margin >= 0.0))
    return 0;
  return p->iterations >= 0 && p->iterations <= MAX_ITERATIONS;
}

static size_t max2(size_t a, size_t b) { return a > b ? a : b; }

size_t drm_climb_work_size(const drm_model *model, const drm_map_spec *spec, const drm_climb_params *params) {
  size_t n, nh, g;
  if (params == NULL || (g = drm_gradient_work_size(model, spec)) == 0 || !params_ok(model, params)) return 0;
  n = (size_t)model->nv;
  nh = (size_t)params->nheld;
  /* the gradient's; J (6 npoints x n), Jh, Jd, Pn, Jd+, P (3 x npoints), x0, x, e; g, g1, dq, q, q1,
   * free; the projector's or the pseudo-inverse's */
  return g + 6 * (size_t)model->npoints * n + 2 * nh * n + n * n + n * nh + 3 * (size_t)model->npoints + 3 * nh +
         6 * n + max2(drm_nullspace_projector_work_size((int)nh, (int)n), drm_pinv_work_size((int)nh, (int)n));
}

typedef struct climb_ws {
  const drm_model *model;
  drm_data *wk;
  const drm_climb_params *p;
  int kJ, kP;
  double *J, *Jh, *Jd, *Pn, *Jp, *P, *x, *free;
  double *lw;
  size_t nlw;
} climb_ws;

/* the held rows' Jacobian Jh (nh x n) at q, and Jd: Jh without the columns of held joints */
static int held_jacobian(climb_ws *c, const double *q) {
  int n = c->model->nv, nh = c->p->nheld, i, j, st;
  size_t rows = 6 * (size_t)c->model->npoints;
  const double *in[1];
  double *out[1];
  in[0] = q;
  out[0] = c->J;
  if ((st = drm_kernel_eval(c->model, c->wk, c->kJ, in, out)) != DRM_OK) return st;
  for (j = 0; j < n; ++j)
    for (i = 0; i < nh; ++i) {
      double v = c->J[6 * (size_t)c->p->held_point[i] + c->p->held_row[i] + j * rows];
      c->Jh[i + (size_t)j * nh] = v;
      c->Jd[i + (size_t)j * nh] = c->free[j] != 0.0 ? v : 0.0;
    }
  return DRM_OK;
}

/* x (nh): the held position rows' coordinates at q [m] (0 for an angular row) */
static int held_positions(climb_ws *c, const double *q, double *x) {
  int i, st;
  const double *in[1];
  double *out[1];
  in[0] = q;
  out[0] = c->P;
  if ((st = drm_kernel_eval(c->model, c->wk, c->kP, in, out)) != DRM_OK) return st;
  for (i = 0; i < c->p->nheld; ++i)
    x[i] = c->p->held_row[i] < 3 ? c->P[3 * (size_t)c->p->held_point[i] + c->p->held_row[i]] : 0.0;
  return DRM_OK;
}

static double clampd(double v, double lo, double hi) { return v < lo ? lo : v > hi ? hi : v; }

int drm_climb(const drm_model *model, drm_data *wk, const drm_map_spec *spec, const drm_climb_params *params,
              const double *q0, double *Q, double *measure, double *drift, int *steps, double *work, size_t nwork) {
  climb_ws c;
  int n, nh, i, j, it, st, round;
  double *gw, *x0, *e, *g, *g1, *dq, *q, *q1, w, cap, drift_now = 0.0;
  size_t ngw;
  drm_ellipsoid el;
  if (steps != NULL) *steps = -1;
  if (model == NULL || wk == NULL || spec == NULL || params == NULL || q0 == NULL || Q == NULL || measure == NULL ||
      steps == NULL || work == NULL)
    return DRM_ERR_NULL;
  if (!drm__dim_ok(model->nv) || !drm__spec_ok(model, spec)) return DRM_ERR_DIM;
  if (!drm__rtol_ok(spec->rtol) || !params_ok(model, params)) return DRM_ERR_DOMAIN;
  if (nwork < drm_climb_work_size(model, spec, params)) return DRM_ERR_WORKSPACE;
  n = model->nv;
  nh = params->nheld;
  if (!drm__all_finite((size_t)n, q0)) return DRM_ERR_NONFINITE;
  if (model->lower == NULL || model->upper == NULL) return DRM_ERR_DIM;
  for (i = 0; i < n; ++i)
    if (!(q0[i] >= model->lower[i] && q0[i] <= model->upper[i])) return DRM_ERR_DOMAIN;
  c.model = model;
  c.wk = wk;
  c.p = params;
  c.kJ = drm_find_kernel(model, DRM_KERNEL_JACOBIANS, -1);
  c.kP = drm_find_kernel(model, DRM_KERNEL_POINT_POSITIONS, -1);
  if (c.kJ < 0 || c.kP < 0) return DRM_ERR_NOT_FOUND;
  ngw = drm_gradient_work_size(model, spec);
  gw = work;
  c.J = gw + ngw;
  c.Jh = c.J + 6 * (size_t)model->npoints * n;
  c.Jd = c.Jh + (size_t)nh * n;
  c.Pn = c.Jd + (size_t)nh * n;
  c.Jp = c.Pn + (size_t)n * n;
  c.P = c.Jp + (size_t)n * nh;
  x0 = c.P + 3 * (size_t)model->npoints;
  c.x = x0 + nh;
  e = c.x + nh;
  g = e + nh;
  g1 = g + n;
  dq = g1 + n;
  q = dq + n;
  q1 = q + n;
  c.free = q1 + n;
  c.lw = c.free + n;
  c.nlw = nwork - (size_t)(c.lw - work);

  memcpy(q, q0, sizeof(double) * (size_t)n);
  if ((st = drm_measure_gradient(model, wk, spec, params->kind, DRM_GRADIENT_AUTO, q, g, NULL, &el, gw, ngw)) != DRM_OK)
    return st;
  w = el.measure;
  if ((st = held_positions(&c, q, x0)) != DRM_OK) return st;
  memcpy(Q, q, sizeof(double) * (size_t)n);
  measure[0] = w;
  if (drift != NULL) drift[0] = 0.0;
  *steps = 0;
  cap = params->max_step;
  for (it = 1; it <= params->iterations && cap >= params->min_step; ++it) {
    double len = 0.0, gn = 0.0, alpha = 1.0;
    /* dq = k (Pn g - g on the held joints): Pn the projector of Jd, whose held joints' columns are
     * zero, so those joints keep still; a joint at a limit that the step pushes out is held too */
    for (j = 0; j < n; ++j) c.free[j] = 1.0;
    for (round = 0; round <= n; ++round) {
      int changed = 0;
      if ((st = held_jacobian(&c, q)) != DRM_OK) return st;
      st = drm_nullspace_projector(nh, n, c.Jd, spec->rtol, c.Pn, NULL, c.lw, c.nlw);
      if (st != DRM_OK) return st;
      for (i = 0; i < n; ++i) {
        double v = 0.0;
        for (j = 0; j < n; ++j) v += c.Pn[i + (size_t)j * n] * g[j];
        dq[i] = params->gain * (c.free[i] != 0.0 ? v : 0.0);
      }
      for (i = 0; i < n; ++i)
        if (c.free[i] != 0.0 && ((q[i] <= model->lower[i] + params->limit_margin && dq[i] < 0.0) ||
                                 (q[i] >= model->upper[i] - params->limit_margin && dq[i] > 0.0))) {
          c.free[i] = 0.0;
          changed = 1;
        }
      if (!changed) break;
    }
    for (i = 0; i < n; ++i) {
      len += dq[i] * dq[i];
      gn += g[i] * g[i];
    }
    len = sqrt(len);
    /* a stationary point on the held task's self-motion manifold (within the limits) */
    if (!(len > 1e-12 * params->gain * sqrt(gn))) break;
    for (i = 0; i < n; ++i) dq[i] *= len > cap ? cap / len : 1.0;
    /* no joint past a limit: shorten the whole step, the next one holds that joint */
    for (i = 0; i < n; ++i) {
      double room = dq[i] > 0.0 ? model->upper[i] - q[i] : model->lower[i] - q[i];
      if (dq[i] != 0.0 && dq[i] * alpha / room > 1.0) alpha = room / dq[i];
    }
    for (i = 0; i < n; ++i) q1[i] = clampd(q[i] + alpha * dq[i], model->lower[i], model->upper[i]);
    /* the held position rows' drift, corrected by Gauss-Newton on the free joints */
    for (round = 0; round <= CORRECTIONS; ++round) {
      double emax = 0.0;
      if ((st = held_positions(&c, q1, c.x)) != DRM_OK) return st;
      for (i = 0; i < nh; ++i) {
        e[i] = params->held_row[i] < 3 ? x0[i] - c.x[i] : 0.0;
        if (fabs(e[i]) > emax) emax = fabs(e[i]);
      }
      drift_now = emax;
      if (round == CORRECTIONS || emax < 1e-14) break;
      if ((st = held_jacobian(&c, q1)) != DRM_OK) return st;
      if ((st = drm_pinv(nh, n, c.Jd, spec->rtol, c.Jp, NULL, c.lw, c.nlw)) != DRM_OK) return st;
      for (i = 0; i < n; ++i) {
        double v = 0.0;
        for (j = 0; j < nh; ++j) v += c.Jp[i + (size_t)j * n] * e[j];
        q1[i] = clampd(q1[i] + v, model->lower[i], model->upper[i]);
      }
    }
    st = drm_measure_gradient(model, wk, spec, params->kind, DRM_GRADIENT_AUTO, q1, g1, NULL, &el, gw, ngw);
    if (st != DRM_OK) return st;
    if (el.measure >= w) {
      memcpy(q, q1, sizeof(double) * (size_t)n);
      memcpy(g, g1, sizeof(double) * (size_t)n);
      w = el.measure;
      if (drift != NULL) drift[it] = drift_now;
    } else {
      /* past the crest: undo the step, shorten the next */
      cap *= 0.5;
      if (drift != NULL) drift[it] = drift[it - 1];
    }
    memcpy(Q + (size_t)it * n, q, sizeof(double) * (size_t)n);
    measure[it] = w;
    *steps = it;
  }
  return DRM_OK;
}
