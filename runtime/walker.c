/* walker.c: the walker's public API (walker.h) and its parameters. The time step is
 * walker_step.c, the controller walker_control.c, the contact problem walker_contact.c
 * (walker_internal.h draws their calls); docs/walker.md explains the formulation and every choice. */
#include <math.h>
#include <stddef.h>
#include <stdint.h>
#include <string.h>

#include "internal.h"
#include "walker_internal.h"

/* the integrator's own settings, not any robot's: time steps per control period, the fraction of a
 * penetration removed per step, and the contact solver's tolerance [m/s], sweeps and regularisation
 * (docs/walker.md, "Time step" and "Contact") */
#define SUBSTEPS 3
#define ERP 0.2
#define SOLVER_TOL 1e-10
#define SOLVER_ITER 1000
#define SOLVER_REG 0.0

void drm_walker_default_params(const drm_walker_model *wm, drm_walker_params *p) {
  int i;
  if (!p) return;
  memset(p, 0, sizeof *p);
  /* the robot's and its controller's settings: the walker table's */
  if (wm) {
    const drm_walker_defaults *d = &wm->defaults;
    for (i = 0; i < 3; ++i) p->kp[i] = d->kp[i];
    p->amp_f5 = d->amp_f5;
    p->amp_w11 = d->amp_w11;
    p->period = d->period;
    p->mu = d->mu;
    p->dt_control = d->dt_control;
    p->v_d = d->v_d;
    p->head_x0 = d->head_x0;
    p->head_z = d->head_z;
    p->head_y = d->head_y;
    p->head_min_z = d->head_min_z;
    p->target_mode = d->target_mode;
    p->target_lead = d->target_lead;
    p->resync_at_swap = d->resync_at_swap;
    p->swap_rule = d->swap_rule;
    p->amp_f6 = d->amp_f6;
    p->period_f6 = d->period_f6;
    p->phase_f6 = d->phase_f6;
    p->amp_f7 = d->amp_f7;
    p->phase_f7 = d->phase_f7;
    p->k_ankle = d->k_ankle;
    p->ankle_rest = d->ankle_rest;
    p->k_trunk = d->k_trunk;
  }
  p->substeps = SUBSTEPS;
  /* the model's joint ranges are hard stops */
  p->limits = 1;
  for (i = 0; i < DRM_WALKER_MAX_NV; ++i) {
    p->lower[i] = -HUGE_VAL;
    p->upper[i] = HUGE_VAL;
  }
  if (wm && wm->model && wm->model->lower && wm->model->upper && wm->model->nv > 0 &&
      wm->model->nv <= DRM_WALKER_MAX_NV)
    for (i = 0; i < wm->model->nv; ++i) {
      p->lower[i] = wm->model->lower[i];
      p->upper[i] = wm->model->upper[i];
    }
  p->erp = ERP;
  p->solver_tol = SOLVER_TOL;
  p->solver_iter = SOLVER_ITER;
  p->solver_reg = SOLVER_REG;
  p->fault = DRM_WALKER_FAULT_NONE;
}

static size_t align_up(size_t x) { return (x + 15u) & ~(size_t)15u; }

static int index_ok(int i, int n) { return i >= 0 && i < n; }

/* a walker table the walker can use: sizes in range, every index inside the model */
static int table_ok(const drm_walker_model *wm) {
  const drm_model *m;
  int i, nv, np;
  if (!wm || !(m = wm->model) || !wm->swap_source || !wm->swap_sign || !wm->contact_point || !wm->contact_foot ||
      !wm->contact_part || !wm->contact_edge || !wm->actuated || !m->damping)
    return 0;
  nv = m->nv, np = m->npoints;
  if (nv < 5 || nv > DRM_WALKER_MAX_NV || np < 1 || wm->ncontacts < 1 || wm->ncontacts > DRM_WALKER_MAX_CONTACTS)
    return 0;
  if (wm->nroot != 4 && wm->nroot != 6) return 0;
  for (i = 0; i < wm->nroot; ++i)
    if (!index_ok(wm->root[i], nv)) return 0;
  for (i = 0; i < nv; ++i)
    if (wm->swap_source[i] < -1 || wm->swap_source[i] >= nv || !(fabs(wm->swap_sign[i]) == 1.0)) return 0;
  for (i = 0; i < wm->ncontacts; ++i)
    if (!index_ok(wm->contact_point[i], np) || (wm->contact_foot[i] != 0 && wm->contact_foot[i] != 1) ||
        !index_ok(wm->contact_part[i], 3) || !index_ok(wm->contact_edge[i], 3))
      return 0;
  return index_ok(wm->swap_point, np) && index_ok(wm->swap_link, nv) && index_ok(wm->head_point, np) &&
         index_ok(wm->neck_point, np) && index_ok(wm->hip_f, nv) && index_ok(wm->knee_f, nv) &&
         index_ok(wm->ankle_f, nv) && index_ok(wm->waist_roll, nv) && index_ok(wm->trunk_pitch, nv) && wm->swap_source[wm->knee_f] >= 0 &&
         wm->swap_source[wm->ankle_f] >= 0 && isfinite(wm->root_origin[0]) && isfinite(wm->root_origin[1]) &&
         isfinite(wm->root_origin[2]);
}

static size_t body_size(const drm_model *m) {
  size_t np = (size_t)m->npoints, nv = (size_t)m->nv;
  return align_up(sizeof(drm_walker)) + align_up(sizeof(double) * 3u * np) + align_up(sizeof(double) * 12u * nv);
}

size_t drm_walker_work_size(const drm_walker_model *wm) {
  size_t wk;
  if (!table_ok(wm)) return 0;
  wk = drm_data_work_size(wm->model);
  if (wk == 0) return 0;
  return (16u + body_size(wm->model) + sizeof(double) - 1u) / sizeof(double) + wk;
}

/* what drm_walker_init accepts, field by field (walker.h, drm_walker_param_range): a real's range
 * open at an infinite end says "finite"; the finite bounds are the integrator's and the enums' */
#define ENTRY(f, kind, n, lo, hi, lo_open, hi_open, e) \
  {#f, kind, n, offsetof(drm_walker_params, f), lo, hi, lo_open, hi_open, e}
#define ANY_REAL(f) ENTRY(f, DRM_WALKER_PARAM_REAL, 1, -HUGE_VAL, HUGE_VAL, 1, 1, NULL)
#define POSITIVE(f) ENTRY(f, DRM_WALKER_PARAM_REAL, 1, 0.0, HUGE_VAL, 1, 1, NULL)
#define NONNEGATIVE(f) ENTRY(f, DRM_WALKER_PARAM_REAL, 1, 0.0, HUGE_VAL, 0, 1, NULL)
#define FRACTION(f) ENTRY(f, DRM_WALKER_PARAM_REAL, 1, 0.0, 1.0, 0, 1, NULL)
#define FLAG(f) ENTRY(f, DRM_WALKER_PARAM_BOOL, 1, 0, 1, 0, 0, NULL)
#define CHOICE(f, e, first, last) ENTRY(f, DRM_WALKER_PARAM_CHOICE, 1, first, last, 0, 0, e)
#define RANGE(f) ENTRY(f, DRM_WALKER_PARAM_LIMITS, DRM_WALKER_MAX_NV, -HUGE_VAL, HUGE_VAL, 0, 0, NULL)
static const drm_walker_param_range param_table[] = {
    ENTRY(kp, DRM_WALKER_PARAM_REAL, 3, -HUGE_VAL, HUGE_VAL, 1, 1, NULL),
    ANY_REAL(amp_f5),
    ANY_REAL(amp_w11),
    POSITIVE(period),
    NONNEGATIVE(mu),
    /* a control period from a microsecond to a second */
    ENTRY(dt_control, DRM_WALKER_PARAM_REAL, 1, 1e-6, 1.0, 0, 0, NULL),
    /* at most ten thousand time steps a period and a million sweeps a step: beyond is a mistake */
    ENTRY(substeps, DRM_WALKER_PARAM_INT, 1, 1, 10000, 0, 0, NULL),
    ANY_REAL(v_d),
    ANY_REAL(head_x0),
    ANY_REAL(head_z),
    ANY_REAL(head_y),
    ANY_REAL(head_min_z),
    CHOICE(target_mode, "drm_walker_target", DRM_WALKER_TARGET_CLOCK, DRM_WALKER_TARGET_STEP),
    ANY_REAL(target_lead),
    FLAG(resync_at_swap),
    CHOICE(swap_rule, "drm_walker_swap_rule", DRM_WALKER_SWAP_FLAT, DRM_WALKER_SWAP_LIFTOFF),
    FLAG(limits),
    RANGE(lower),
    RANGE(upper),
    FRACTION(erp),
    POSITIVE(solver_tol),
    ENTRY(solver_iter, DRM_WALKER_PARAM_INT, 1, 1, 1000000, 0, 0, NULL),
    FRACTION(solver_reg),
    ANY_REAL(amp_f6),
    POSITIVE(period_f6),
    ANY_REAL(phase_f6),
    ANY_REAL(amp_f7),
    ANY_REAL(phase_f7),
    NONNEGATIVE(k_ankle),
    ANY_REAL(ankle_rest),
    NONNEGATIVE(k_trunk),
    ANY_REAL(k_roll),
    ANY_REAL(d_roll),
    ANY_REAL(k_level),
    ANY_REAL(d_level),
    CHOICE(fault, "drm_walker_fault", DRM_WALKER_FAULT_NONE, DRM_WALKER_FAULT_PULL),
};
#undef ENTRY
#undef ANY_REAL
#undef POSITIVE
#undef NONNEGATIVE
#undef FRACTION
#undef FLAG
#undef CHOICE
#undef RANGE
#define NPARAMS ((int)(sizeof param_table / sizeof param_table[0]))

int drm_walker_param_count(void) { return NPARAMS; }

int drm_walker_param_info(int i, drm_walker_param_range *out) {
  if (!out) return DRM_ERR_NULL;
  if (i < 0 || i >= NPARAMS) return DRM_ERR_DIM;
  *out = param_table[i];
  return DRM_OK;
}

static int in_range(const drm_walker_param_range *r, double x) {
  return (r->lo_open ? x > r->lo : x >= r->lo) && (r->hi_open ? x < r->hi : x <= r->hi);
}

static int params_ok(const drm_walker_params *p, int nv) {
  const char *base = (const char *)p;
  int t, i;
  for (t = 0; t < NPARAMS; ++t) {
    const drm_walker_param_range *r = &param_table[t];
    int real = r->kind == DRM_WALKER_PARAM_REAL || r->kind == DRM_WALKER_PARAM_LIMITS;
    int n = r->kind == DRM_WALKER_PARAM_LIMITS ? nv : r->count;
    for (i = 0; i < n; ++i) {
      double x;
      int v;
      if (real) {
        memcpy(&x, base + r->offset + sizeof(double) * (size_t)i, sizeof x);
      } else {
        memcpy(&v, base + r->offset + sizeof(int) * (size_t)i, sizeof v);
        x = (double)v;
      }
      if (!in_range(r, x)) return 0;
    }
  }
  /* a joint's range must hold a point */
  for (i = 0; i < nv; ++i)
    if (!(p->lower[i] < p->upper[i])) return 0;
  return 1;
}

int drm_walker_init(double *work, size_t nwork, const drm_walker_model *wm, const drm_walker_params *p,
                    drm_walker **out) {
  uintptr_t a;
  drm_walker *w;
  const drm_model *m;
  char *base;
  size_t need, np, nv, used;
  int st;
  if (!work || !wm || !p || !out) return DRM_ERR_NULL;
  need = drm_walker_work_size(wm);
  if (need == 0) return DRM_ERR_DIM;
  if (nwork < need) return DRM_ERR_WORKSPACE;
  m = wm->model;
  if (!params_ok(p, m->nv)) return DRM_ERR_DOMAIN;
  a = ((uintptr_t)work + 15u) & ~(uintptr_t)15u;
  w = (drm_walker *)a;
  memset(w, 0, sizeof *w);
  base = (char *)w + align_up(sizeof(drm_walker));
  np = (size_t)m->npoints, nv = (size_t)m->nv;
  w->P = (double *)(void *)base;
  base += align_up(sizeof(double) * 3u * np);
  w->poses = (double *)(void *)base;
  base += align_up(sizeof(double) * 12u * nv);
  w->wm = wm;
  w->m = m;
  w->p = *p;
  w->nv = m->nv;
  w->np = m->npoints;
  w->nc = wm->ncontacts;
  w->h = p->dt_control / (double)p->substeps;
  w->knee_s = wm->swap_source[wm->knee_f];
  w->ankle_s = wm->swap_source[wm->ankle_f];
  /* the kernels' data after the walker's own part, on the next double */
  used = ((size_t)(base - (char *)work) + sizeof(double) - 1u) / sizeof(double);
  st = drm_data_init(&w->wk, m, work + used, nwork - used);
  if (st != DRM_OK) return st;
  w->k_mhg = drm_find_kernel(m, DRM_KERNEL_MASS_BIAS_GRAVITY, -1);
  w->k_P = drm_find_kernel(m, DRM_KERNEL_POINT_POSITIONS, -1);
  w->k_step = drm_find_kernel(m, DRM_KERNEL_CONTACT_DYNAMICS, wm->ncontacts);
  w->k_com = drm_find_kernel(m, DRM_KERNEL_COM, -1);
  w->k_poses = drm_find_kernel(m, DRM_KERNEL_LINK_POSES, -1);
  w->k_Jhead = drm_find_kernel(m, DRM_KERNEL_JACOBIAN, wm->head_point);
  w->k_Jswap = drm_find_kernel(m, DRM_KERNEL_JACOBIAN, wm->swap_point);
  if (w->k_mhg < 0 || w->k_P < 0 || w->k_step < 0 || w->k_com < 0 || w->k_poses < 0 || w->k_Jhead < 0 ||
      w->k_Jswap < 0)
    return DRM_ERR_NOT_FOUND;
  w->s.nv = w->nv;
  *out = w;
  return DRM_OK;
}

static void reset_stats(drm_walker_state *s) {
  s->max_step_contact_work = -HUGE_VAL;
  s->min_normal_impulse = HUGE_VAL;
  s->max_friction_ratio = 0.0;
  s->min_foot_z = HUGE_VAL;
  s->period_min_foot_z = HUGE_VAL;
  s->max_stop_overrun = -HUGE_VAL;
}

int drm_walker_reset(drm_walker *w, const double *q, const double *qd, int side) {
  int st, nv, i;
  if (!w || !q || !qd) return DRM_ERR_NULL;
  if (side != 0 && side != 1) return DRM_ERR_DOMAIN;
  nv = w->nv;
  if (!drm__all_finite((size_t)nv, q) || !drm__all_finite((size_t)nv, qd)) return DRM_ERR_NONFINITE;
  /* a foot below the floor is no state to start from */
  if ((st = walker__eval1(w, w->k_P, q, w->P)) != DRM_OK) return st;
  for (i = 0; i < w->nc; ++i)
    if (w->P[2 + 3 * w->wm->contact_point[i]] < -1e-3) return DRM_ERR_DOMAIN;
  memset(&w->s, 0, sizeof w->s);
  memset(w->prev_stop, 0, sizeof w->prev_stop);
  memset(w->warm_c, 0, sizeof w->warm_c);
  memset(w->warm_lo, 0, sizeof w->warm_lo);
  memset(w->warm_hi, 0, sizeof w->warm_hi);
  w->prev_load = w->prev_slip = 0u;
  w->flight = 0;
  w->swing_air = 1;
  w->s.nv = nv;
  memcpy(w->s.q, q, sizeof(double) * (size_t)nv);
  memcpy(w->s.qd, qd, sizeof(double) * (size_t)nv);
  w->s.side = side;
  reset_stats(&w->s);
  if ((st = walker__mark_head(w)) != DRM_OK) return st;
  if ((st = walker__control(w)) != DRM_OK) return st;
  if ((st = walker__refresh(w)) != DRM_OK) return st;
  w->s.energy0 = w->s.energy;
  memcpy(w->s.q_swap, q, sizeof(double) * (size_t)nv);
  memcpy(w->s.qd_swap, qd, sizeof(double) * (size_t)nv);
  w->s.n_ev = 0;
  return DRM_OK;
}

/* a numerical failure inside the loop is reported as a fall, not an error; kernel and argument
 * errors are returned */
static int soft(drm_walker *w, int st) {
  if (st == DRM_ERR_NOT_SPD || st == DRM_ERR_NONFINITE || st == DRM_ERR_OVERFLOW) {
    walker__fall(w, DRM_WALKER_EV_FAILURE);
    return DRM_OK;
  }
  return st;
}

int drm_walker_step(drm_walker *w) {
  drm_walker_state *s;
  int st, k, steps0;
  if (!w) return DRM_ERR_NULL;
  s = &w->s;
  s->n_ev = 0;
  s->ev_lost = 0;
  if (s->fell) return DRM_OK;
  s->period_min_foot_z = HUGE_VAL;
  steps0 = s->steps;
  if ((st = walker__control(w)) != DRM_OK) return soft(w, st);
  for (k = 0; k < w->p.substeps && !s->fell; ++k) {
    if ((st = walker__step(w, 1)) != DRM_OK) return soft(w, st);
    if (w->p.resync_at_swap && s->steps != steps0) break; /* the period ends at the swap */
  }
  if ((st = walker__refresh(w)) != DRM_OK) return soft(w, st);
  return DRM_OK;
}

int drm_walker_integrate(drm_walker *w, const double *tau, double duration, int nsteps) {
  int k, st, nv;
  double keep;
  if (!w || !tau) return DRM_ERR_NULL;
  nv = w->nv;
  if (nsteps < 1 || !isfinite(duration) || duration <= 0.0 || !drm__all_finite((size_t)nv, tau))
    return DRM_ERR_DOMAIN;
  memcpy(w->s.tau, tau, sizeof(double) * (size_t)nv);
  for (k = 0; k < DRM_WALKER_NSRC; ++k) w->src_tau[k] = 0.0; /* the caller's torque books as the first source */
  keep = w->h;
  w->h = duration / (double)nsteps;
  for (k = 0; k < nsteps && !w->s.fell; ++k)
    if ((st = walker__step(w, 0)) != DRM_OK) break;
  w->h = keep;
  if (k < nsteps && !w->s.fell) return st;
  return walker__refresh(w);
}

int drm_walker_get_state(const drm_walker *w, drm_walker_state *out) {
  if (!w || !out) return DRM_ERR_NULL;
  *out = w->s;
  return DRM_OK;
}

int drm_walker_points(drm_walker *w, double *P) {
  int st, k;
  if (!w || !P) return DRM_ERR_NULL;
  if ((st = walker__eval1(w, w->k_P, w->s.q, w->P)) != DRM_OK) return st;
  memcpy(P, w->P, sizeof(double) * 3u * (size_t)w->np);
  if (w->s.side)
    for (k = 0; k < w->np; ++k) P[1 + 3 * k] = -P[1 + 3 * k];
  return DRM_OK;
}

int drm_walker_swap_map(drm_walker *w, const double *q, const double *qd, double *qn, double *qdn) {
  if (!w || !q || !qd || !qn || !qdn) return DRM_ERR_NULL;
  return walker__swap_map(w, q, qd, qn, qdn);
}

int drm_walker_contact_law(int k, const double *W, const double *b, double mu, double *p) {
  int n = 2 + k;
  if (!W || !b || !p) return DRM_ERR_NULL;
  if (k < 1 || k > WGROUP) return DRM_ERR_DIM;
  if (!isfinite(mu) || mu < 0.0) return DRM_ERR_DOMAIN;
  if (!drm__all_finite((size_t)(n * n), W) || !drm__all_finite((size_t)n, b)) return DRM_ERR_NONFINITE;
  return walker__group(k, W, n, b, mu, p) ? DRM_OK : DRM_ERR_NO_CONVERGENCE;
}
