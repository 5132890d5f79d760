/* walker_step.c: one time step of the walker (docs/walker.md, "Time step"), its energy ledger, the
 * contact states and events it reads off the impulses, and the support swap with its relabelling
 * (walker__swap_map, which drm_walker_swap_map exposes). */
#include <math.h>
#include <string.h>

#include "internal.h"
#include "walker_internal.h"

/* a normal impulse above this carries load [N s] (far below a walking body's weight over a step) */
#define LOAD_EPS 1e-9
/* a contact point that ends the step this close to the floor, unloaded, rests on it [m] */
#define TOUCH_EPS 1e-7
/* a loaded contact point sliding faster than this slips [m/s] */
#define SLIP_EPS 1e-6

static int eval(drm_walker *w, int k, const double *q, const double *qd, double *out0, double *out1,
                double *out2) {
  const double *in[2];
  double *out[3];
  in[0] = q;
  in[1] = qd;
  out[0] = out0;
  out[1] = out1;
  out[2] = out2;
  return drm_kernel_eval(w->m, &w->wk, k, in, out);
}

int walker__eval_state(drm_walker *w, const double *q, const double *qd) {
  const double *in[2];
  double *out[5];
  in[0] = q;
  in[1] = qd;
  out[0] = w->M;
  out[1] = w->hb;
  out[2] = w->g;
  out[3] = w->Pc;
  out[4] = w->Jc;
  return drm_kernel_eval(w->m, &w->wk, w->k_step, in, out);
}

void walker__log(drm_walker *w, int kind, int arg) {
  drm_walker_state *s = &w->s;
  if (s->n_ev < DRM_WALKER_MAX_EVENTS) {
    s->ev_kind[s->n_ev] = kind;
    s->ev_t[s->n_ev] = s->t;
    s->ev_arg[s->n_ev] = arg;
    s->n_ev++;
  } else {
    s->ev_lost++;
  }
}

void walker__fall(drm_walker *w, int reason) {
  w->s.fell = 1;
  w->s.fall_reason = reason;
  w->s.fall_t = w->s.t;
  w->s.fall_phase = w->s.phase;
  walker__log(w, reason, 0);
}

/* the passive springs: the trunk pitch spring on q9 and the return springs on both ankles (the
 * walker table's defaults set both, k_trunk = 117 and k_ankle = 44; either is off at 0): their
 * torque into f, their energy as the return value */
static double springs(const drm_walker *w, const double *q, double *f) {
  double k = w->p.k_ankle, e = 0.0;
  int j[2], a;
  if (w->p.k_trunk != 0.0) {
    int t = w->wm->trunk_pitch;
    if (f) f[t] -= w->p.k_trunk * q[t];
    e += 0.5 * w->p.k_trunk * q[t] * q[t];
  }
  if (k == 0.0) return e;
  j[0] = w->wm->ankle_f;
  j[1] = w->ankle_s;
  for (a = 0; a < 2; ++a) {
    double d = q[j[a]] - w->p.ankle_rest;
    if (f) f[j[a]] -= k * d;
    e += 0.5 * k * d * d;
  }
  return e;
}

/* each torque source's work over the step at its mean velocity (drm_walker_state.work_source):
 * the single-joint torques the controller held (src_tau), eq. (25)'s as the rest of wt (the
 * actuators' work), the springs' at the step's start q, as springs() applied them */
static void book_sources(drm_walker *w, const double *vnew, double wt) {
  drm_walker_state *s = &w->s;
  double h = w->h, wk[DRM_WALKER_NSRC], rest = wt;
  int k, a;
#define VM(j) (0.5 * (s->qd[j] + vnew[j]))
  for (k = 0; k < DRM_WALKER_NSRC; ++k) wk[k] = 0.0;
  for (k = 0; k < DRM_WALKER_NSRC; ++k)
    if (walker__one_joint_source(k)) {
      wk[k] = h * w->src_tau[k] * VM(w->src_joint[k]);
      rest -= wk[k];
    }
  wk[DRM_WALKER_SRC_TASK] = rest;
  if (w->p.k_trunk != 0.0) {
    int t = w->wm->trunk_pitch;
    wk[DRM_WALKER_SRC_TRUNK_SPRING] = h * -w->p.k_trunk * s->q[t] * VM(t);
  }
  if (w->p.k_ankle != 0.0) {
    int j[2];
    j[0] = w->wm->ankle_f;
    j[1] = w->ankle_s;
    for (a = 0; a < 2; ++a)
      wk[DRM_WALKER_SRC_ANKLE_SPRING] += h * -w->p.k_ankle * (s->q[j[a]] - w->p.ankle_rest) * VM(j[a]);
  }
#undef VM
  for (k = 0; k < DRM_WALKER_NSRC; ++k) {
    s->work_source[k] += wk[k];
    s->work_source_abs[k] += fabs(wk[k]);
  }
}

double walker__energy(drm_walker *w, const double *q, const double *qd, int *st) {
  double c[3], e = 0.0;
  const double *G = w->m->gravity;
  int i, j, nv = w->nv;
  const double *in[1];
  double *out[1];
  if ((*st = eval(w, w->k_mhg, q, qd, w->M, w->hb, w->g)) != DRM_OK) return 0.0;
  in[0] = q;
  out[0] = c;
  if ((*st = drm_kernel_eval(w->m, &w->wk, w->k_com, in, out)) != DRM_OK) return 0.0;
  for (j = 0; j < nv; ++j)
    for (i = 0; i < nv; ++i) e += 0.5 * qd[i] * w->M[i + j * nv] * qd[j];
  e -= w->m->total_mass * (G[0] * c[0] + G[1] * c[1] + G[2] * c[2]);
  return e + springs(w, q, NULL);
}

/* the contact index of the same part and edge on the other foot (the swap relabels the feet) */
static int partner(const drm_walker *w, int c) {
  const drm_walker_model *wm = w->wm;
  int k;
  for (k = 0; k < w->nc; ++k)
    if (wm->contact_foot[k] != wm->contact_foot[c] && wm->contact_part[k] == wm->contact_part[c] &&
        wm->contact_edge[k] == wm->contact_edge[c])
      return k;
  return c;
}

static unsigned swap_mask(const drm_walker *w, unsigned m) {
  unsigned out = 0u;
  int c;
  for (c = 0; c < w->nc; ++c)
    if (m & (1u << c)) out |= 1u << partner(w, c);
  return out;
}

static unsigned foot_bits(const drm_walker *w, unsigned m, int foot, int part) {
  unsigned out = 0u;
  int c;
  for (c = 0; c < w->nc; ++c)
    if ((m & (1u << c)) && w->wm->contact_foot[c] == foot && (part < 0 || w->wm->contact_part[c] == part))
      out |= 1u << c;
  return out;
}

static int classify(const drm_walker *w, unsigned touch) {
  int heel = foot_bits(w, touch, 0, 0) != 0, front = foot_bits(w, touch, 0, 1) != 0 || foot_bits(w, touch, 0, 2) != 0;
  if (heel && front) return DRM_WALKER_FLAT;
  if (front) return DRM_WALKER_TOE;
  if (heel) return DRM_WALKER_HEEL;
  return DRM_WALKER_AIR;
}

/* the relabelling: the floating toe link becomes the root. Joint coordinates trade roles
 * (swap_source), the new root pose is that link's pose in the other side's model, and the mirror
 * S takes the whole state into the right-support model of the reflected world. */
int walker__swap_map(drm_walker *w, const double *q, const double *qd, double *qn, double *qdn) {
  const drm_walker_model *wm;
  const double *R, *J = NULL;
  double origin[3];
  int i, r, st, nv;
  wm = w->wm;
  nv = w->nv;
  if (!drm__all_finite((size_t)nv, q) || !drm__all_finite((size_t)nv, qd)) return DRM_ERR_NONFINITE;
  if ((st = walker__eval1(w, w->k_P, q, w->P)) != DRM_OK) return st;
  if ((st = walker__eval1(w, w->k_poses, q, w->poses)) != DRM_OK) return st;
  if ((st = walker__eval1(w, w->k_Jswap, q, w->J6)) != DRM_OK) return st;
  J = w->J6;
  R = w->poses + 12 * wm->swap_link + 3; /* its rotation, column-major */
  /* a root that only pitches needs a floating toe link that only pitches */
  if (wm->nroot == 4 && !(fabs(R[4] - 1.0) < 1e-9)) return DRM_ERR_DOMAIN;
  for (i = 0; i < nv; ++i) {
    qn[i] = wm->swap_source[i] >= 0 ? q[wm->swap_source[i]] : 0.0;
    qdn[i] = wm->swap_source[i] >= 0 ? qd[wm->swap_source[i]] : 0.0;
  }
  /* the other side's model has its root origin at the reflection of this one's */
  origin[0] = wm->root_origin[0];
  origin[1] = -wm->root_origin[1];
  origin[2] = wm->root_origin[2];
  for (r = 0; r < 3; ++r) {
    double v = 0.0;
    for (i = 0; i < nv; ++i) v += J[r + 6 * i] * qd[i];
    qn[wm->root[r]] = w->P[r + 3 * wm->swap_point] - origin[r];
    qdn[wm->root[r]] = v;
  }
  if (wm->nroot == 4) {
    double wy = 0.0;
    for (i = 0; i < nv; ++i) wy += J[4 + 6 * i] * qd[i];
    qn[wm->root[3]] = atan2(R[6], R[0]); /* R = Ry(th): R(0,2) = sin th, R(0,0) = cos th */
    qdn[wm->root[3]] = wy;
  } else {
    /* R = Rz(yaw) Ry(pitch) Rx(roll); R(i, j) = R[i + 3 j] */
    double om[3] = {0.0, 0.0, 0.0}, yaw, pitch, roll, cy, sy, cp, sp, rate_roll;
    for (r = 0; r < 3; ++r)
      for (i = 0; i < nv; ++i) om[r] += J[3 + r + 6 * i] * qd[i];
    yaw = atan2(R[1], R[0]);
    pitch = atan2(-R[2], sqrt(R[0] * R[0] + R[1] * R[1]));
    roll = atan2(R[5], R[8]);
    cy = cos(yaw), sy = sin(yaw), cp = cos(pitch), sp = sin(pitch);
    /* the world angular velocity is yaw' e_z + pitch' Rz e_y + roll' Rz Ry e_x: solved for the rates
     * (|pitch| < pi/2: the toe link is never upright) */
    if (!(cp > 1e-6)) return DRM_ERR_DOMAIN;
    rate_roll = (om[0] * cy + om[1] * sy) / cp;
    qn[wm->root[3]] = yaw;
    qn[wm->root[4]] = pitch;
    qn[wm->root[5]] = roll;
    qdn[wm->root[3]] = om[2] + rate_roll * sp;
    qdn[wm->root[4]] = -om[0] * sy + om[1] * cy;
    qdn[wm->root[5]] = rate_roll;
  }
  for (i = 0; i < nv; ++i) {
    qn[i] *= wm->swap_sign[i];
    qdn[i] *= wm->swap_sign[i];
  }
  /* finite rates can still give an infinite root rate (|qd| ~ 1e300) */
  return drm__all_finite((size_t)nv, qn) && drm__all_finite((size_t)nv, qdn) ? DRM_OK : DRM_ERR_OVERFLOW;
}

static int do_swap(drm_walker *w) {
  drm_walker_state *s = &w->s;
  double qn[WNV], qdn[WNV];
  int st, nv = w->nv;
  memcpy(s->q_pre_swap, s->q, sizeof(double) * (size_t)nv);
  memcpy(s->qd_pre_swap, s->qd, sizeof(double) * (size_t)nv);
  if ((st = walker__swap_map(w, s->q, s->qd, qn, qdn)) != DRM_OK) return st;
  if (w->p.fault == DRM_WALKER_FAULT_SWAP_SNAP) {
    /* the old model's level snap: the new root put on the floor, flat */
    int r;
    for (r = 2; r < w->wm->nroot; ++r) qn[w->wm->root[r]] = qdn[w->wm->root[r]] = 0.0;
  }
  memcpy(s->q, qn, sizeof(double) * (size_t)nv);
  memcpy(s->qd, qdn, sizeof(double) * (size_t)nv);
  memcpy(s->q_swap, qn, sizeof(double) * (size_t)nv);
  memcpy(s->qd_swap, qdn, sizeof(double) * (size_t)nv);
  s->side ^= 1;
  s->steps += 1;
  s->t1 = s->t;
  s->contact_mask = swap_mask(w, s->contact_mask);
  s->load_mask = swap_mask(w, s->load_mask);
  s->slip_mask = swap_mask(w, s->slip_mask);
  {
    /* the warm start follows the relabelling: contacts to their partners, y mirrored */
    double wc[WNC][3];
    int c;
    memcpy(wc, w->warm_c, sizeof wc);
    for (c = 0; c < w->nc; ++c) {
      int k = partner(w, c);
      w->warm_c[k][0] = wc[c][0];
      w->warm_c[k][1] = -wc[c][1];
      w->warm_c[k][2] = wc[c][2];
    }
    memset(w->warm_lo, 0, sizeof w->warm_lo);
    memset(w->warm_hi, 0, sizeof w->warm_hi);
  }
  w->prev_load = swap_mask(w, w->prev_load);
  w->prev_slip = swap_mask(w, w->prev_slip);
  s->phase = classify(w, s->contact_mask);
  s->double_support = foot_bits(w, s->contact_mask, 1, -1) != 0;
  w->swing_air = !s->double_support;
  walker__log(w, DRM_WALKER_EV_SWAP, s->side);
  return walker__mark_head(w);
}

/* does the swap rule hand the support over after this step? */
static int swap_due(const drm_walker *w) {
  unsigned touch = w->s.contact_mask, load = w->s.load_mask;
  int f_load = foot_bits(w, load, 1, -1) != 0, s_touch = foot_bits(w, touch, 0, -1) != 0;
  if (!f_load) return 0;
  if (!s_touch) return 1;
  /* a landing needs a foot that was in the air: in double support after a swap the old
   * supporting foot, still on the ground, is not landing */
  if (!w->swing_air) return 0;
  switch (w->p.swap_rule) {
  case DRM_WALKER_SWAP_STRIKE:
    return 1;
  case DRM_WALKER_SWAP_LIFTOFF:
    return 0;
  default:
    return foot_bits(w, touch, 1, 0) != 0 && foot_bits(w, touch, 1, 1) != 0;
  }
}

int walker__step(drm_walker *w, int swaps) {
  drm_walker_state *s = &w->s;
  walker_problem *pr = &w->pr;
  const double *D = w->m->damping;
  int nv = w->nv, i, a, c, st;
  double h = w->h, vnew[WNV], wt = 0.0, wd = 0.0, wc = 0.0, wi = 0.0, ws = 0.0;
  unsigned load = 0u, touch = 0u, slip = 0u;
  int stop_now[WNV];
  memcpy(s->q_step, s->q, sizeof(double) * (size_t)nv);
  memcpy(s->qd_step, s->qd, sizeof(double) * (size_t)nv);
  if ((st = walker__eval_state(w, s->q, s->qd)) != DRM_OK) return st;
  for (c = 0; c < w->nc; ++c) {
    double z = w->Pc[2 + 3 * c];
    if (z < s->min_foot_z) s->min_foot_z = z;
    if (z < s->period_min_foot_z) s->period_min_foot_z = z;
  }
  for (i = 0; i < nv; ++i) w->f[i] = s->tau[i] - w->hb[i] - w->g[i];
  springs(w, s->q, w->f);
  if ((st = walker__free_velocity(w, s->qd)) != DRM_OK) return st;
  if ((st = walker__contact_rows(w, 1)) != DRM_OK) return st;
  if ((st = walker__contact_solve(w)) != DRM_OK) return st;
  walker__apply_impulses(w, vnew);
  if (!drm__all_finite((size_t)nv, vnew)) return DRM_ERR_NONFINITE;
  if (pr->iters > s->solver_iter_max) s->solver_iter_max = pr->iters;
  if (!pr->converged) s->solver_unconverged++;
  if (pr->restarted) s->solver_restarts++;
  if (pr->relaxed) s->solver_relaxed++;
  s->solver_local_fail += pr->local_fail;
  if (pr->change > s->solver_change_max) s->solver_change_max = pr->change;
  /* the ledger: each force's work over the step at the step's mean velocity (v + v+) / 2, the
   * discrete counterpart of the integral of F . v; with it the step's own change of kinetic energy
   * at fixed q is exactly the sum of the works (docs/walker.md, "Energy"). Apart, the impulses'
   * p . (u_free + u+) / 2: the kinetic energy (A's metric) they add against the same step without
   * them, <= 0 for impulses that push and friction that opposes (the impact invariant) */
  for (i = 0; i < nv; ++i) {
    double vm = 0.5 * (s->qd[i] + vnew[i]);
    wt += h * s->tau[i] * vm;
    wd += h * D[i] * vnew[i] * vm;
  }
  book_sources(w, vnew, wt);
  for (i = 0; i < nv; ++i) s->stop_torque[i] = 0.0, stop_now[i] = 0;
  for (c = 0; c < w->nc; ++c) s->force[c][0] = s->force[c][1] = s->force[c][2] = 0.0;
  for (a = 0; a < pr->nb; ++a) {
    const walker_block *b = &pr->blk[a];
    double u[2 + WGROUP];
    int r, k;
    for (r = 0; r < b->nrows; ++r) {
      double v = 0.0, v0 = 0.0;
      for (i = 0; i < nv; ++i) {
        v += pr->J[b->row + r + i * WROWS] * vnew[i];
        v0 += pr->J[b->row + r + i * WROWS] * s->qd[i];
      }
      u[r] = v;
      wc += 0.5 * pr->p[b->row + r] * (v0 + v);
      wi += 0.5 * pr->p[b->row + r] * (pr->ufree[b->row + r] + v);
    }
    if (b->kind == 0) {
      double S = 0.0, pt = sqrt(pr->p[b->row] * pr->p[b->row] + pr->p[b->row + 1] * pr->p[b->row + 1]);
      int slides = sqrt(u[0] * u[0] + u[1] * u[1]) > SLIP_EPS;
      for (k = 0; k < b->npts; ++k) S += pr->p[b->row + 2 + k];
      if (S > 0.0 && w->p.mu > 0.0 && pt / (w->p.mu * S) > s->max_friction_ratio)
        s->max_friction_ratio = pt / (w->p.mu * S);
      for (k = 0; k < b->npts; ++k) {
        int cc = b->contact[k], nrow = b->row + 2 + k;
        double pn = pr->p[nrow], gt = pr->gap_term[nrow], share = S > 0.0 ? pn / S : 0.0;
        if (gt < 0.0) ws += pn * -gt;
        if (pn < s->min_normal_impulse) s->min_normal_impulse = pn;
        s->force[cc][0] = share * pr->p[b->row] / h;
        s->force[cc][1] = share * pr->p[b->row + 1] / h;
        s->force[cc][2] = pn / h;
        s->slip_velocity[cc][0] = u[0];
        s->slip_velocity[cc][1] = u[1];
        if (pn > LOAD_EPS) {
          load |= 1u << cc;
          touch |= 1u << cc;
          if (slides) slip |= 1u << cc;
        } else if (b->gap[k] + h * u[2 + k] <= TOUCH_EPS) {
          touch |= 1u << cc;
        }
      }
    } else {
      double pn = pr->p[b->row], gt = pr->gap_term[b->row];
      if (gt < 0.0) ws += pn * -gt;
      if (pn < s->min_normal_impulse) s->min_normal_impulse = pn;
      s->stop_torque[b->index] += b->sign * pn / h;
      if (pn > LOAD_EPS) stop_now[b->index] = 1;
    }
  }
  for (c = 0; c < w->nc; ++c)
    if (!(touch & (1u << c))) s->slip_velocity[c][0] = s->slip_velocity[c][1] = 0.0;
  s->work_tau += wt;
  s->work_damp += wd;
  s->work_contact += wc;
  s->work_stab += ws;
  if (wi - ws > s->max_step_contact_work) s->max_step_contact_work = wi - ws;
  /* integrate */
  for (i = 0; i < nv; ++i) {
    s->qd[i] = vnew[i];
    s->q[i] += h * vnew[i];
  }
  s->t += h;
  if (w->p.limits)
    for (i = 0; i < nv; ++i) {
      double o = fmax(w->p.lower[i] - s->q[i], s->q[i] - w->p.upper[i]);
      if (o > s->max_stop_overrun) s->max_stop_overrun = o;
    }
  /* contact states and their events */
  for (c = 0; c < w->nc; ++c) {
    unsigned bit = 1u << c;
    if ((load & bit) && !(w->prev_load & bit)) walker__log(w, DRM_WALKER_EV_TOUCHDOWN, c);
    if (!(load & bit) && (w->prev_load & bit)) walker__log(w, DRM_WALKER_EV_RELEASE, c);
    if ((slip & bit) && !(w->prev_slip & bit)) walker__log(w, DRM_WALKER_EV_SLIP, c);
    if (!(slip & bit) && (w->prev_slip & bit) && (load & bit)) walker__log(w, DRM_WALKER_EV_STICK, c);
  }
  for (i = 0; i < nv; ++i) {
    if (stop_now[i] && !w->prev_stop[i]) walker__log(w, DRM_WALKER_EV_STOP, i);
    if (!stop_now[i] && w->prev_stop[i]) walker__log(w, DRM_WALKER_EV_STOP_OFF, i);
    w->prev_stop[i] = stop_now[i];
  }
  if (load == 0u) {
    if (!w->flight) walker__log(w, DRM_WALKER_EV_FLIGHT, 0);
    w->flight = 1;
    s->flight_time += h;
  } else {
    w->flight = 0;
  }
  w->prev_load = load;
  w->prev_slip = slip;
  s->contact_mask = touch;
  s->load_mask = load;
  s->slip_mask = slip;
  s->phase = classify(w, touch);
  s->double_support = foot_bits(w, touch, 1, -1) != 0;
  if (!s->double_support) w->swing_air = 1;
  for (i = 0; i < nv; ++i)
    if (!(fabs(s->qd[i]) <= 1e3)) {
      /* a state that runs away without overflowing is a numerical failure, not a walk: no joint of
       * a walking robot turns at 1000 rad/s */
      walker__fall(w, DRM_WALKER_EV_FAILURE);
      return DRM_OK;
    }
  if (swaps && swap_due(w)) return do_swap(w);
  return DRM_OK;
}

int walker__refresh(drm_walker *w) {
  drm_walker_state *s = &w->s;
  int st, c;
  const double *in[1];
  double *out[1];
  s->energy = walker__energy(w, s->q, s->qd, &st);
  if (st != DRM_OK) return st;
  in[0] = s->q;
  out[0] = w->P;
  if ((st = drm_kernel_eval(w->m, &w->wk, w->k_P, in, out)) != DRM_OK) return st;
  for (c = 0; c < w->nc; ++c) {
    double z = w->P[2 + 3 * w->wm->contact_point[c]];
    if (z < s->min_foot_z) s->min_foot_z = z;
    if (z < s->period_min_foot_z) s->period_min_foot_z = z;
  }
  if (!s->fell && w->P[2 + 3 * w->wm->head_point] < w->p.head_min_z) walker__fall(w, DRM_WALKER_EV_COLLAPSE);
  return DRM_OK;
}
