/* walker.c: the paper's walking humanoid as a hybrid system on the extended right-support model.
 * See walker.h for the interface and docs/walker.md for the formulation and every choice. */
#include <math.h>
#include <stdint.h>
#include <string.h>

#include "drm.h"
#include "internal.h"
#include "walker.h"

#define NV DRM_WALKER_NV
#define NX (2 * NV + 3) /* q, q', and the work accumulators (tau, damping, friction) */
#define MAXC 6          /* contact rows of an impact or of the double-support constraint */
#define NEVF 9          /* event functions */
#define MAX_EVENTS_PER_PERIOD 24

/* coordinate indices in humanoid_r_ext */
enum { I_TX = 0, I_TY = 1, I_TZ = 2, I_Q1 = 3 };
#define IQ(k) (2 + (k)) /* joint qk, k = 1..18 */

/* event functions: a transition fires when one goes from > 0 to <= 0 */
enum {
  G_LIFTOFF = 0,
  G_HEEL_UNLOAD = 1,
  G_HEEL_DOWN = 2,
  G_CONE = 3,
  G_SLIP_STOP = 4,
  G_HEEL_STRIKE = 5,
  G_FOOT_FLAT = 6,
  G_DS_HEEL_LIFT = 7,
  G_COLLAPSE = 8
};

/* the inputs of a kernel's last successful evaluation into its own output slot (qd unused for
 * kernels of q alone) */
typedef struct kcache {
  int valid;
  double q[NV], qd[NV];
} kcache;

typedef struct dyn_out {
  double qdd[NV];
  double lambda[4];   /* tx, ty, tz, q1 */
  double fheel[3];    /* double support heel reaction */
  double pfric;       /* friction power */
} dyn_out;

/* dynamics()'s last successful result and every input it read that can change after init (the
 * params, the model and the kernel and point indices cannot) */
typedef struct dcache {
  int valid, mode, double_support;
  double q[NV], qd[NV], tau[NV], h_impl, u_slip[2], anchor[3];
  dyn_out o;
} dcache;

struct drm_walker {
  const drm_model *m;
  drm_walker_params p;
  drm_walker_state s;
  drm_work wk;
  int k_M, k_h, k_g, k_P, k_com, k_Jhead, k_J[3], k_jd_heel;
  int k_Mhg; /* M, h and g in one call (-1: a model without it; the three apart) */
  int pt_head, pt_neck, pt_heel, pt_ball, pt_toe, pt_ball_s;
  double u_slip[2];      /* slip direction used while |v| is ~0 */
  double anchor[3];      /* double support: the landing heel's pinned position (model world) */
  int ev_budget;
  double h_impl;         /* semi-implicit Euler: the step whose damping is taken implicitly (0: RK4) */
  /* kernel outputs, written only through eval_cached: M(q), h(q, q'), g(q), P(q) (3 x npoints) */
  double M[NV * NV], h[NV], g[NV], P[3 * 32];
  kcache c_M, c_h, c_g, c_P;
  dcache c_dyn;
  /* scratch */
  double b[NV];
  double A[NV * NV], rhs[NV * (MAXC + 1)], J[6 * NV], C[MAXC * NV];
};

static const double *kdamp(const drm_walker *w) { return w->m->damping; }

void drm_walker_default_params(drm_walker_params *p) {
  if (!p) return;
  p->kp[0] = 20.0;
  p->kp[1] = 290.0;
  p->kp[2] = 1100.0;
  p->amp_f5 = 20.0;
  p->amp_w11 = 50.0;
  p->period = 1.85;
  p->mu = 0.7;
  p->dt_control = 3.0e-3;
  p->substeps = 1; /* one semi-implicit Euler step per 3 ms period (RK4 would need 40) */
  p->integrator = DRM_WALKER_EULER;
  p->v_d = 2.15 / 3.6;
  p->head_x0 = 0.0;
  p->head_z = 2.14;
  p->head_y = 0.0;
  p->head_min_z = 1.0;
  p->baumgarte = 40.0;
  p->t_event_tol = 1e-10;
  p->strike_ahead = 0.21;
  p->k_toe = 1000.0;
  p->toe_min = -0.3;
  p->target_mode = DRM_WALKER_TARGET_STEP;
  p->target_lead = 3.8;
  p->resync_at_swap = 1;
}

static size_t align_up(size_t x) { return (x + 15u) & ~(size_t)15u; }

size_t drm_walker_size(const drm_model *m) {
  if (!m || m->nv != NV || m->npoints > 32) return 0;
  return 16u + align_up(sizeof(drm_walker)) + drm_work_size(m);
}

static int params_ok(const drm_walker_params *p) {
  int i;
  for (i = 0; i < 3; ++i)
    if (!isfinite(p->kp[i])) return 0;
  return isfinite(p->amp_f5) && isfinite(p->amp_w11) && isfinite(p->period) && p->period > 0.0 &&
         isfinite(p->mu) && p->mu >= 0.0 && isfinite(p->dt_control) && p->dt_control > 0.0 && p->substeps >= 1 &&
         p->substeps <= 100000 && (p->integrator == DRM_WALKER_RK4 || p->integrator == DRM_WALKER_EULER) && isfinite(p->v_d) && isfinite(p->head_x0) && isfinite(p->head_z) &&
         isfinite(p->head_y) && isfinite(p->head_min_z) && isfinite(p->baumgarte) && p->baumgarte >= 0.0 &&
         isfinite(p->t_event_tol) && p->t_event_tol > 0.0 && isfinite(p->strike_ahead) &&
         isfinite(p->k_toe) && p->k_toe >= 0.0 && isfinite(p->toe_min) && p->toe_min <= 0.0 &&
         (p->target_mode == DRM_WALKER_TARGET_CLOCK || p->target_mode == DRM_WALKER_TARGET_STEP) &&
         isfinite(p->target_lead) && (p->resync_at_swap == 0 || p->resync_at_swap == 1);
}

int drm_walker_init(void *buf, size_t nbytes, const drm_model *m, const drm_walker_params *p, drm_walker **out) {
  uintptr_t a;
  drm_walker *w;
  size_t need;
  int st, i;
  static const char *const jac_pts[3] = {"heel_f", "ball_f", "toe_f"};
  if (!buf || !m || !p || !out) return DRM_ERR_NULL;
  need = drm_walker_size(m);
  if (need == 0) return DRM_ERR_DIM;
  if (nbytes < need) return DRM_ERR_WORKSPACE;
  if (!params_ok(p)) return DRM_ERR_DOMAIN;
  a = ((uintptr_t)buf + 15u) & ~(uintptr_t)15u;
  w = (drm_walker *)a;
  memset(w, 0, sizeof *w); /* every cache (kcache, dcache) invalid */
  w->m = m;
  w->p = *p;
  w->h_impl = p->integrator == DRM_WALKER_EULER ? p->dt_control / (double)p->substeps : 0.0;
  st = drm_work_init(&w->wk, m, (char *)w + align_up(sizeof(drm_walker)),
                     nbytes - (size_t)(a - (uintptr_t)buf) - align_up(sizeof(drm_walker)));
  if (st != DRM_OK) return st;
  w->pt_head = drm_find_point(m, "head");
  w->pt_neck = drm_find_point(m, "neck");
  w->pt_heel = drm_find_point(m, "heel_f");
  w->pt_ball = drm_find_point(m, "ball_f");
  w->pt_toe = drm_find_point(m, "toe_f");
  w->pt_ball_s = drm_find_point(m, "ball_s");
  if (w->pt_head < 0 || w->pt_neck < 0 || w->pt_heel < 0 || w->pt_ball < 0 || w->pt_toe < 0 || w->pt_ball_s < 0)
    return DRM_ERR_NOT_FOUND;
  w->k_M = drm_find_kernel(m, DRM_KERNEL_MASS_MATRIX, -1);
  w->k_h = drm_find_kernel(m, DRM_KERNEL_BIAS, -1);
  w->k_g = drm_find_kernel(m, DRM_KERNEL_GRAVITY, -1);
  w->k_P = drm_find_kernel(m, DRM_KERNEL_POINT_POSITIONS, -1);
  w->k_com = drm_find_kernel(m, DRM_KERNEL_COM, -1);
  w->k_Jhead = drm_find_kernel(m, DRM_KERNEL_JACOBIAN, w->pt_head);
  w->k_jd_heel = drm_find_kernel(m, DRM_KERNEL_JACOBIAN_DOT_QDOT, w->pt_heel);
  w->k_Mhg = drm_find_kernel(m, DRM_KERNEL_MASS_BIAS_GRAVITY, -1);
  for (i = 0; i < 3; ++i) {
    int pt = drm_find_point(m, jac_pts[i]);
    w->k_J[i] = drm_find_kernel(m, DRM_KERNEL_JACOBIAN, pt);
    if (w->k_J[i] < 0) return DRM_ERR_NOT_FOUND;
  }
  if (w->k_M < 0 || w->k_h < 0 || w->k_g < 0 || w->k_P < 0 || w->k_com < 0 || w->k_Jhead < 0 || w->k_jd_heel < 0)
    return DRM_ERR_NOT_FOUND;
  *out = w;
  return DRM_OK;
}

/* ---- small dense helpers (column-major) --------------------------------------------------- */

/* solve A X = B by Gaussian elimination with partial pivoting; A (n x n) and B (n x nrhs) are
 * overwritten. DRM_ERR_NOT_SPD (singular) if a pivot falls below 1e-13 of the largest entry. */
static int lu_solve(int n, double *A, int nrhs, double *B) {
  int i, j, k, r;
  double amax = 0.0;
  for (i = 0; i < n * n; ++i)
    if (fabs(A[i]) > amax) amax = fabs(A[i]);
  if (!(amax > 0.0) || !isfinite(amax)) return DRM_ERR_NOT_SPD;
  for (k = 0; k < n; ++k) {
    int piv = k;
    double best = fabs(A[k + k * n]);
    for (i = k + 1; i < n; ++i)
      if (fabs(A[i + k * n]) > best) best = fabs(A[i + k * n]), piv = i;
    if (best <= 1e-13 * amax) return DRM_ERR_NOT_SPD;
    if (piv != k) {
      for (j = 0; j < n; ++j) {
        double t = A[k + j * n];
        A[k + j * n] = A[piv + j * n];
        A[piv + j * n] = t;
      }
      for (r = 0; r < nrhs; ++r) {
        double t = B[k + r * n];
        B[k + r * n] = B[piv + r * n];
        B[piv + r * n] = t;
      }
    }
    for (i = k + 1; i < n; ++i) {
      double f = A[i + k * n] / A[k + k * n];
      if (f == 0.0) continue;
      for (j = k + 1; j < n; ++j) A[i + j * n] -= f * A[k + j * n];
      for (r = 0; r < nrhs; ++r) B[i + r * n] -= f * B[k + r * n];
    }
  }
  for (r = 0; r < nrhs; ++r)
    for (i = n - 1; i >= 0; --i) {
      double s = B[i + r * n];
      for (j = i + 1; j < n; ++j) s -= A[i + j * n] * B[j + r * n];
      B[i + r * n] = s / A[i + i * n];
    }
  return DRM_OK;
}

static int all_finite(int n, const double *x) {
  int i;
  for (i = 0; i < n; ++i)
    if (!isfinite(x[i])) return 0;
  return 1;
}

/* ---- kernels ------------------------------------------------------------------------------ */

static int eval1(drm_walker *w, int k, const double *q, const double *qd, double *out) {
  const double *in[2];
  double *o[1];
  in[0] = q;
  in[1] = qd;
  o[0] = out;
  return drm_kernel_eval(w->m, &w->wk, k, in, o);
}

/* whether c holds the result for the inputs (q, qd), and marking that it does */
static int cache_hit(const kcache *c, const double *q, const double *qd) {
  return c->valid && memcmp(c->q, q, sizeof c->q) == 0 && (!qd || memcmp(c->qd, qd, sizeof c->qd) == 0);
}

static void cache_set(kcache *c, const double *q, const double *qd) {
  memcpy(c->q, q, sizeof c->q);
  if (qd) memcpy(c->qd, qd, sizeof c->qd);
  c->valid = 1;
}

/* eval1 into a cached output: a kernel is a pure function of its inputs, so when they are the same
 * bytes as at its last successful call, out still holds the result (one control period asks for
 * M, h, g at the same state up to five times). qd is NULL for kernels of q alone. */
static int eval_cached(drm_walker *w, kcache *c, int k, const double *q, const double *qd, double *out) {
  int st;
  if (cache_hit(c, q, qd)) return DRM_OK;
  c->valid = 0; /* a failed call may have written out partly */
  if ((st = eval1(w, k, q, qd, out)) != DRM_OK) return st;
  cache_set(c, q, qd);
  return DRM_OK;
}

/* M, h and g at (q, qd) into w->M, w->h, w->g: when all three are stale, one call of the combined
 * kernel (the kinematics and trigonometry once instead of three times; the same doubles as the
 * three kernels'). If it fails, the three calls apart, which then say what failed, as before. */
static int eval_mhg(drm_walker *w, const double *q, const double *qd) {
  int st;
  if (w->k_Mhg >= 0 && !cache_hit(&w->c_M, q, NULL) && !cache_hit(&w->c_h, q, qd) &&
      !cache_hit(&w->c_g, q, NULL)) {
    const double *in[2];
    double *out[3];
    in[0] = q;
    in[1] = qd;
    out[0] = w->M;
    out[1] = w->h;
    out[2] = w->g;
    w->c_M.valid = w->c_h.valid = w->c_g.valid = 0; /* a failed call may have written out partly */
    if (drm_kernel_eval(w->m, &w->wk, w->k_Mhg, in, out) == DRM_OK) {
      cache_set(&w->c_M, q, NULL);
      cache_set(&w->c_h, q, qd);
      cache_set(&w->c_g, q, NULL);
      return DRM_OK;
    }
  }
  if ((st = eval_cached(w, &w->c_M, w->k_M, q, NULL, w->M)) != DRM_OK) return st;
  if ((st = eval_cached(w, &w->c_h, w->k_h, q, qd, w->h)) != DRM_OK) return st;
  return eval_cached(w, &w->c_g, w->k_g, q, NULL, w->g);
}

static void cache_invalidate(drm_walker *w) {
  w->c_M.valid = w->c_h.valid = w->c_g.valid = w->c_P.valid = 0;
  w->c_dyn.valid = 0;
}

/* how far the supporting toe joint is beyond its range (toe_min - q1 where q1 < toe_min, else 0):
 * the stop is a spring k_toe on it (torque in dynamics_eval, potential in energy) */
static double toe_overrun(const drm_walker *w, const double *q) {
  return q[I_Q1] < w->p.toe_min ? w->p.toe_min - q[I_Q1] : 0.0;
}

/* locked coordinates of a mode: tx, ty (sticking), tz (always), q1 (foot flat) */
static void locked_of(int mode, int *lk) {
  int i;
  for (i = 0; i < NV; ++i) lk[i] = 0;
  lk[I_TZ] = 1;
  if (mode == DRM_WALKER_FLAT || mode == DRM_WALKER_TOE) lk[I_TX] = lk[I_TY] = 1;
  if (mode == DRM_WALKER_FLAT || mode == DRM_WALKER_SLIP_FLAT) lk[I_Q1] = 1;
}

static int is_slip(int mode) { return mode == DRM_WALKER_SLIP_FLAT || mode == DRM_WALKER_SLIP_TOE; }
static int q1_locked(int mode) { return mode == DRM_WALKER_FLAT || mode == DRM_WALKER_SLIP_FLAT; }

/* contact rows on the full coordinates: the linear rows `rows` (bits x=1, y=2, z=4) of point
 * kernels kidx[0..npts); rows with no component on the free coordinates or dependent on earlier
 * ones (Gram-Schmidt, Euclidean metric on the free columns) are dropped. C: (MAXC x NV). */
static int contact_rows(drm_walker *w, const double *q, const int *lk, int npts, const int *kidx, const int *rows,
                        double *C, int *nc) {
  double basis[MAXC * NV];
  int a, r, i, k, st, n = 0;
  for (a = 0; a < npts; ++a) {
    st = eval1(w, kidx[a], q, NULL, w->J);
    if (st != DRM_OK) return st;
    for (r = 0; r < 3; ++r) {
      double v[NV], nrm0 = 0.0, nrm = 0.0;
      if (!(rows[a] & (1 << r))) continue;
      if (n >= MAXC) break;
      for (i = 0; i < NV; ++i) {
        v[i] = lk[i] ? 0.0 : w->J[r + i * 6];
        nrm0 += v[i] * v[i];
      }
      if (nrm0 < 1e-24) continue;
      for (k = 0; k < n; ++k) {
        double d = 0.0;
        for (i = 0; i < NV; ++i) d += basis[k * NV + i] * v[i];
        for (i = 0; i < NV; ++i) v[i] -= d * basis[k * NV + i];
      }
      for (i = 0; i < NV; ++i) nrm += v[i] * v[i];
      if (nrm < 1e-16 * nrm0) continue;
      nrm = sqrt(nrm);
      for (i = 0; i < NV; ++i) {
        basis[n * NV + i] = v[i] / nrm;
        C[n + i * MAXC] = lk[i] ? 0.0 : w->J[r + i * 6];
      }
      ++n;
    }
  }
  *nc = n;
  return DRM_OK;
}

/* ---- dynamics ----------------------------------------------------------------------------- */

/* w->A (nf x nf) = M_FF + h D_F, the free rows' matrix with implicit damping (semi-implicit
 * Euler; h = 0 for RK4) */
static void pack_free(drm_walker *w, const int *F, int nf, const double *D) {
  int i, j;
  for (j = 0; j < nf; ++j)
    for (i = 0; i < nf; ++i) w->A[i + j * nf] = w->M[F[i] + F[j] * NV];
  for (i = 0; i < nf; ++i) w->A[i + i * nf] += w->h_impl * D[F[i]];
}

/* the lower triangle of M_FF + h D_F packed straight into L and factored there (Cholesky) */
static int factor_free(drm_walker *w, const int *F, int nf, const double *D, double *L) {
  int i, j;
  for (j = 0; j < nf; ++j) {
    const double *Mj = w->M + F[j] * NV;
    for (i = j; i < nf; ++i) L[i + j * nf] = Mj[F[i]];
    L[j + j * nf] += w->h_impl * D[F[j]];
  }
  return drm__cholesky(nf, L, L);
}

/* solve A qdd_F = rhs (w->rhs, nf) for A = M_FF + h D_F, symmetric positive definite without
 * friction rows: its lower triangle goes straight into L and is factored there (Cholesky, about
 * half of LU's work); LU (pivoting) still takes what Cholesky declines, the statuses as before.
 * M is finite (the kernel checks it) and a non-finite A or rhs fails as it did through the
 * checking drm_cholesky and drm_cholesky_solve (NOT_SPD, then LU's own verdict; NONFINITE). */
static int solve_spd(drm_walker *w, const int *F, int nf, const double *D) {
  double L[NV * NV];
  int st;
  if (factor_free(w, F, nf, D, L) != DRM_OK) {
    pack_free(w, F, nf, D);
    return lu_solve(nf, w->A, 1, w->rhs);
  }
  st = drm__cholesky_solve(nf, L, 1, w->rhs);
  return st == DRM_ERR_OVERFLOW ? DRM_ERR_NONFINITE : st;
}

/* the friction rows' factor on coordinate i while slipping in direction u: f_t = -mu u f_n */
static double fric_coef(int i, double mu, const double *u) {
  return i == I_TX ? mu * u[0] : i == I_TY ? mu * u[1] : 0.0;
}

/* w->A = M_FF + h D_F, plus the friction rows' mu u M_zF while slipping (unsymmetric: for LU) */
static void pack_slip(drm_walker *w, const int *F, int nf, const double *D, int slip, const double *u) {
  int i, j;
  pack_free(w, F, nf, D);
  if (slip)
    for (i = 0; i < nf; ++i)
      if (F[i] == I_TX || F[i] == I_TY)
        for (j = 0; j < nf; ++j) w->A[i + j * nf] += fric_coef(F[i], w->p.mu, u) * w->M[I_TZ + F[j] * NV];
}

/* slip without double support: A = S + c m^T with S = M_FF + h D_F (SPD), c = mu (u_x e_tx + u_y
 * e_ty) on the free rows and m = M_zF, a rank-one update, so A^-1 rhs = y - z (m.y) / (1 + m.z)
 * with y = S^-1 rhs, z = S^-1 c from one Cholesky factor (Sherman-Morrison; det A = det S (1 + m.z),
 * so a small denominator is the same singularity LU would meet). rhs (w->rhs) already holds the
 * friction term; what Cholesky declines, or a denominator near zero, goes to LU on the full A. */
static int solve_slip(drm_walker *w, const int *F, int nf, const double *D, const double *u) {
  double L[NV * NV], r0[NV], *y = w->rhs, *z = w->rhs + nf, my = 0.0, mz = 0.0, den;
  int j, st;
  memcpy(r0, y, sizeof(double) * (size_t)nf);
  for (j = 0; j < nf; ++j) z[j] = fric_coef(F[j], w->p.mu, u);
  if (factor_free(w, F, nf, D, L) == DRM_OK) {
    st = drm__cholesky_solve(nf, L, 2, y);
    if (st != DRM_OK) return st == DRM_ERR_OVERFLOW ? DRM_ERR_NONFINITE : st;
    for (j = 0; j < nf; ++j) {
      my += w->M[I_TZ + F[j] * NV] * y[j];
      mz += w->M[I_TZ + F[j] * NV] * z[j];
    }
    den = 1.0 + mz;
    if (fabs(den) > 1e-12 * (1.0 + fabs(mz))) {
      for (j = 0; j < nf; ++j) y[j] -= z[j] * (my / den);
      return DRM_OK;
    }
  }
  memcpy(y, r0, sizeof(double) * (size_t)nf);
  pack_slip(w, F, nf, D, 1, u);
  return lu_solve(nf, w->A, 1, y);
}

/* accelerations of the current mode at (q, qd) under w->s.tau, and the constraint forces */
static int dynamics_eval(drm_walker *w, const double *q, const double *qd, dyn_out *o) {
  int lk[NV], F[NV], nf = 0, i, j, a, st = DRM_OK, slip, nc = 0;
  const double *D = kdamp(w);
  const double *tau = w->s.tau;
  double u[2] = {0.0, 0.0}, mu = w->p.mu, full[4];
  double Cf[MAXC * NV];
  int mode = w->s.mode;
  memset(o, 0, sizeof *o);
  if ((st = eval_mhg(w, q, qd)) != DRM_OK) return st;
  for (i = 0; i < NV; ++i) w->b[i] = w->h[i] + w->g[i] + D[i] * qd[i] - tau[i];
  /* the supporting toe joint's range: a passive stop (spring) beyond toe_min */
  w->b[I_Q1] -= w->p.k_toe * toe_overrun(w, q);
  locked_of(mode, lk);
  for (i = 0; i < NV; ++i)
    if (!lk[i]) F[nf++] = i;
  slip = is_slip(mode);
  if (slip) {
    double v = sqrt(qd[I_TX] * qd[I_TX] + qd[I_TY] * qd[I_TY]);
    if (v > 1e-9) {
      u[0] = qd[I_TX] / v;
      u[1] = qd[I_TY] / v;
    } else {
      u[0] = w->u_slip[0];
      u[1] = w->u_slip[1];
    }
  }
  /* free rows: M_FF qdd + b_F = Q_F, with friction Q_t = -mu u lambda_z and lambda_z = M_zF qdd + b_z */
  for (i = 0; i < nf; ++i) w->rhs[i] = -w->b[F[i]];
  if (slip)
    for (i = 0; i < nf; ++i)
      if (F[i] == I_TX || F[i] == I_TY) w->rhs[i] -= fric_coef(F[i], mu, u) * w->b[I_TZ];
  if (w->s.double_support)
    pack_slip(w, F, nf, D, slip, u); /* solved below, with the heel pin */
  else if (slip)
    st = solve_slip(w, F, nf, D, u);
  else
    st = solve_spd(w, F, nf, D);
  if (!w->s.double_support && st != DRM_OK) return st;
  /* double support: the landing heel is pinned (Baumgarte-stabilised) */
  if (w->s.double_support) {
    int kk[1], rr[1];
    const double *P = w->P;
    double jd[6], Ajj[NV * NV];
    kk[0] = w->k_J[0];
    rr[0] = 7;
    if ((st = contact_rows(w, q, lk, 1, kk, rr, Cf, &nc)) != DRM_OK) return st;
    if ((st = eval_cached(w, &w->c_P, w->k_P, q, NULL, w->P)) != DRM_OK) return st;
    if ((st = eval1(w, w->k_jd_heel, q, qd, jd)) != DRM_OK) return st;
    for (a = 0; a < nc; ++a)
      for (i = 0; i < nf; ++i) w->rhs[i + (a + 1) * nf] = Cf[a + F[i] * MAXC];
    memcpy(Ajj, w->A, sizeof(double) * (size_t)(nf * nf));
    if ((st = lu_solve(nf, Ajj, nc + 1, w->rhs)) != DRM_OK) return st;
    if (nc > 0) {
      /* G f = -(C A^-1 rhs + J'q' + 2 beta C q' + beta^2 (p - anchor)) on the kept rows */
      double G[MAXC * MAXC], fr[MAXC], bt = w->p.baumgarte;
      int rowsel[MAXC], r;
      /* which cartesian row each kept constraint row is: match against the J rows */
      if ((st = eval1(w, w->k_J[0], q, NULL, w->J)) != DRM_OK) return st;
      for (a = 0; a < nc; ++a) {
        rowsel[a] = 0;
        for (r = 0; r < 3; ++r) {
          double d = 0.0;
          for (i = 0; i < NV; ++i) d += fabs((lk[i] ? 0.0 : w->J[r + i * 6]) - Cf[a + i * MAXC]);
          if (d == 0.0) {
            rowsel[a] = r;
            break;
          }
        }
      }
      for (a = 0; a < nc; ++a) {
        double s = 0.0, vel = 0.0;
        for (i = 0; i < nf; ++i) s += Cf[a + F[i] * MAXC] * w->rhs[i];
        for (i = 0; i < NV; ++i) vel += Cf[a + i * MAXC] * qd[i];
        r = rowsel[a];
        fr[a] = -(s + jd[r] + 2.0 * bt * vel + bt * bt * (P[r + 3 * w->pt_heel] - w->anchor[r]));
        for (j = 0; j < nc; ++j) {
          double gsum = 0.0;
          for (i = 0; i < nf; ++i) gsum += Cf[a + F[i] * MAXC] * w->rhs[i + (j + 1) * nf];
          G[a + j * nc] = gsum;
        }
      }
      if ((st = lu_solve(nc, G, 1, fr)) != DRM_OK) return st;
      for (i = 0; i < nf; ++i) {
        double s = w->rhs[i];
        for (a = 0; a < nc; ++a) s += w->rhs[i + (a + 1) * nf] * fr[a];
        w->rhs[i] = s;
      }
      for (a = 0; a < nc; ++a) o->fheel[rowsel[a]] = fr[a];
    }
  }
  for (i = 0; i < nf; ++i) o->qdd[F[i]] = w->rhs[i];
  /* the generalized contact force on the rows that can be locked (tx, ty, tz, q1): M qdd + b,
   * minus the heel's share J_heel^T f_heel; the free rows' would be zero (their equations hold) */
  for (i = 0; i < 4; ++i) {
    double s = w->b[i];
    for (j = 0; j < nf; ++j) s += w->M[i + F[j] * NV] * o->qdd[F[j]];
    full[i] = s;
  }
  if (w->s.double_support) {
    if ((st = eval1(w, w->k_J[0], q, NULL, w->J)) != DRM_OK) return st;
    for (i = 0; i < 4; ++i)
      for (a = 0; a < 3; ++a) full[i] -= w->J[a + i * 6] * o->fheel[a];
  }
  for (i = 0; i < 4; ++i) o->lambda[i] = full[i];
  if (slip) {
    o->lambda[0] = -mu * u[0] * full[I_TZ];
    o->lambda[1] = -mu * u[1] * full[I_TZ];
    o->pfric = o->lambda[0] * qd[I_TX] + o->lambda[1] * qd[I_TY];
  }
  if (!all_finite(NV, o->qdd) || !all_finite(4, o->lambda)) return DRM_ERR_NONFINITE;
  return DRM_OK;
}

/* dynamics_eval, or its last result when every input it reads has the same bytes as then: a
 * control period without events asks at the same state three times (settle, events at x0, the
 * Euler step) and then twice (events at x1, refresh). Only o is reused; the scratch a computation
 * leaves is read by no one after it (b: dynamics_eval only; A, rhs, J: written before every read;
 * M, h, g, P: read only after eval_cached at the reader's own state). */
static int dynamics(drm_walker *w, const double *q, const double *qd, dyn_out *o) {
  dcache *c = &w->c_dyn;
  int st;
  if (c->valid && c->mode == w->s.mode && c->double_support == w->s.double_support &&
      memcmp(c->q, q, sizeof c->q) == 0 && memcmp(c->qd, qd, sizeof c->qd) == 0 &&
      memcmp(c->tau, w->s.tau, sizeof c->tau) == 0 && memcmp(&c->h_impl, &w->h_impl, sizeof c->h_impl) == 0 &&
      memcmp(c->u_slip, w->u_slip, sizeof c->u_slip) == 0 && memcmp(c->anchor, w->anchor, sizeof c->anchor) == 0) {
    *o = c->o;
    return DRM_OK;
  }
  c->valid = 0;
  if ((st = dynamics_eval(w, q, qd, o)) != DRM_OK) return st;
  c->mode = w->s.mode;
  c->double_support = w->s.double_support;
  memcpy(c->q, q, sizeof c->q);
  memcpy(c->qd, qd, sizeof c->qd);
  memcpy(c->tau, w->s.tau, sizeof c->tau);
  c->h_impl = w->h_impl;
  memcpy(c->u_slip, w->u_slip, sizeof c->u_slip);
  memcpy(c->anchor, w->anchor, sizeof c->anchor);
  c->o = *o;
  c->valid = 1;
  return DRM_OK;
}

static int deriv(drm_walker *w, const double *x, double *dx, dyn_out *o) {
  const double *D = kdamp(w);
  int i, st;
  double pt = 0.0, pd = 0.0;
  st = dynamics(w, x, x + NV, o);
  if (st != DRM_OK) return st;
  for (i = 0; i < NV; ++i) {
    dx[i] = x[NV + i];
    dx[NV + i] = o->qdd[i];
    pt += w->s.tau[i] * x[NV + i];
    pd += D[i] * x[NV + i] * x[NV + i];
  }
  dx[2 * NV] = pt;
  dx[2 * NV + 1] = pd;
  dx[2 * NV + 2] = o->pfric;
  return DRM_OK;
}

static int rk4(drm_walker *w, const double *x0, double hstep, double *x1) {
  double k1[NX], k2[NX], k3[NX], k4[NX], xt[NX];
  dyn_out o;
  int i, st;
  if ((st = deriv(w, x0, k1, &o)) != DRM_OK) return st;
  for (i = 0; i < NX; ++i) xt[i] = x0[i] + 0.5 * hstep * k1[i];
  if ((st = deriv(w, xt, k2, &o)) != DRM_OK) return st;
  for (i = 0; i < NX; ++i) xt[i] = x0[i] + 0.5 * hstep * k2[i];
  if ((st = deriv(w, xt, k3, &o)) != DRM_OK) return st;
  for (i = 0; i < NX; ++i) xt[i] = x0[i] + hstep * k3[i];
  if ((st = deriv(w, xt, k4, &o)) != DRM_OK) return st;
  for (i = 0; i < NX; ++i) x1[i] = x0[i] + hstep / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
  /* locked coordinates stay exactly where they are */
  {
    int lk[NV];
    locked_of(w->s.mode, lk);
    for (i = 0; i < NV; ++i)
      if (lk[i]) {
        x1[i] = x0[i];
        x1[NV + i] = 0.0;
      }
  }
  return all_finite(NX, x1) ? DRM_OK : DRM_ERR_NONFINITE;
}

/* semi-implicit Euler with implicit damping: v1 = v0 + h a (a from (M_FF + h D_F) a = -b_F),
 * q1 = q0 + h v1; the work integrals use v1, the velocity the step moves with */
static int euler(drm_walker *w, const double *x0, double hstep, double *x1) {
  const double *D = kdamp(w);
  double keep = w->h_impl, pt = 0.0, pd = 0.0, pf;
  dyn_out o;
  int i, st, lk[NV];
  w->h_impl = hstep;
  st = dynamics(w, x0, x0 + NV, &o);
  w->h_impl = keep;
  if (st != DRM_OK) return st;
  locked_of(w->s.mode, lk);
  for (i = 0; i < NV; ++i) {
    double v = lk[i] ? 0.0 : x0[NV + i] + hstep * o.qdd[i];
    x1[NV + i] = v;
    x1[i] = lk[i] ? x0[i] : x0[i] + hstep * v;
    pt += w->s.tau[i] * v;
    pd += D[i] * v * v;
  }
  pf = o.lambda[0] * x1[NV + I_TX] + o.lambda[1] * x1[NV + I_TY];
  x1[2 * NV] = x0[2 * NV] + hstep * pt;
  x1[2 * NV + 1] = x0[2 * NV + 1] + hstep * pd;
  x1[2 * NV + 2] = x0[2 * NV + 2] + (is_slip(w->s.mode) ? hstep * pf : 0.0);
  return all_finite(NX, x1) ? DRM_OK : DRM_ERR_NONFINITE;
}

static int advance(drm_walker *w, const double *x0, double hstep, double *x1) {
  return w->p.integrator == DRM_WALKER_EULER ? euler(w, x0, hstep, x1) : rk4(w, x0, hstep, x1);
}

/* ---- events ------------------------------------------------------------------------------- */

static int events(drm_walker *w, const double *x, double *gv, int *active, dyn_out *o) {
  int mode = w->s.mode, st, i;
  const double *P = w->P;
  double dummy[NX];
  if ((st = deriv(w, x, dummy, o)) != DRM_OK) return st;
  if ((st = eval_cached(w, &w->c_P, w->k_P, x, NULL, w->P)) != DRM_OK) return st;
  for (i = 0; i < NEVF; ++i) active[i] = 0, gv[i] = 1.0;
  active[G_LIFTOFF] = 1;
  gv[G_LIFTOFF] = o->lambda[2];
  if (q1_locked(mode)) {
    active[G_HEEL_UNLOAD] = 1;
    gv[G_HEEL_UNLOAD] = -o->lambda[3];
  } else {
    active[G_HEEL_DOWN] = 1;
    gv[G_HEEL_DOWN] = -x[I_Q1];
  }
  if (!is_slip(mode)) {
    active[G_CONE] = 1;
    gv[G_CONE] = w->p.mu * o->lambda[2] - sqrt(o->lambda[0] * o->lambda[0] + o->lambda[1] * o->lambda[1]);
  } else {
    active[G_SLIP_STOP] = 1;
    gv[G_SLIP_STOP] = x[NV + I_TX] * w->u_slip[0] + x[NV + I_TY] * w->u_slip[1];
  }
  if (!w->s.double_support) {
    /* a landing counts once the floating heel is strike_ahead in front of the supporting toe
     * joint: then the foot's lower point (heel or ball) reaching the ground is the strike, even if
     * it was already below while scuffing behind (compass-gait convention, docs/walker.md) */
    int sb = w->pt_ball_s;
    double zl = P[2 + 3 * w->pt_heel] < P[2 + 3 * w->pt_ball] ? P[2 + 3 * w->pt_heel] : P[2 + 3 * w->pt_ball];
    active[G_HEEL_STRIKE] = 1;
    gv[G_HEEL_STRIKE] = P[0 + 3 * w->pt_heel] > P[0 + 3 * sb] + w->p.strike_ahead ? zl : 1.0;
  } else {
    active[G_FOOT_FLAT] = 1;
    gv[G_FOOT_FLAT] = P[2 + 3 * w->pt_ball];
    active[G_DS_HEEL_LIFT] = 1;
    gv[G_DS_HEEL_LIFT] = o->fheel[2];
  }
  active[G_COLLAPSE] = 1;
  gv[G_COLLAPSE] = P[2 + 3 * w->pt_head] - w->p.head_min_z;
  return DRM_OK;
}

static void log_event(drm_walker *w, int kind) {
  drm_walker_state *s = &w->s;
  if (s->n_ev < DRM_WALKER_MAX_EVENTS) {
    s->ev_kind[s->n_ev] = kind;
    s->ev_t[s->n_ev] = s->t;
    s->ev_mode[s->n_ev] = s->mode;
    s->n_ev++;
  }
}

static void fall(drm_walker *w, int reason) {
  w->s.fell = 1;
  w->s.fall_reason = reason;
  w->s.fall_t = w->s.t;
  w->s.fall_mode = w->s.mode;
  log_event(w, reason);
}

static double kinetic(drm_walker *w, const double *q, const double *qd, int *st) {
  int i, j, nz[NV], n = 0;
  double e = 0.0;
  *st = eval_cached(w, &w->c_M, w->k_M, q, NULL, w->M);
  if (*st != DRM_OK) return 0.0;
  /* a term with a zero rate (a locked coordinate's) is a signed zero, which leaves the sum as it
   * is (M is finite): the sum over the others alone, in the same order, is the same double */
  for (i = 0; i < NV; ++i)
    if (qd[i] != 0.0) nz[n++] = i;
  for (j = 0; j < n; ++j)
    for (i = 0; i < n; ++i) e += 0.5 * qd[nz[i]] * w->M[nz[i] + nz[j] * NV] * qd[nz[j]];
  return e;
}

static int energy(drm_walker *w, double *E) {
  double c[3];
  int st;
  double k = kinetic(w, w->s.q, w->s.qd, &st);
  if (st != DRM_OK) return st;
  if ((st = eval1(w, w->k_com, w->s.q, NULL, c)) != DRM_OK) return st;
  *E = k - w->m->total_mass * (w->m->gravity[0] * c[0] + w->m->gravity[1] * c[1] + w->m->gravity[2] * c[2]);
  /* the toe stop is a spring: its potential belongs to the energy */
  *E += 0.5 * w->p.k_toe * toe_overrun(w, w->s.q) * toe_overrun(w, w->s.q);
  return DRM_OK;
}

static int impact_C(drm_walker *w, const double *C, int nc);

/* plastic impact on rows of point kernels (see contact_rows): the rows, then impact_C */
static int impact_rows(drm_walker *w, int npts, const int *kidx, const int *rows) {
  int lk[NV], st, nc;
  double C[MAXC * NV];
  locked_of(w->s.mode, lk);
  if ((st = contact_rows(w, w->s.q, lk, npts, kidx, rows, C, &nc)) != DRM_OK) return st;
  return nc == 0 ? DRM_OK : impact_C(w, C, nc);
}

int drm_walker_impact(drm_walker *w, int point, int rows) {
  int k;
  if (!w) return DRM_ERR_NULL;
  if (point < 0 || point >= w->m->npoints || rows < 1 || rows > 7) return DRM_ERR_DOMAIN;
  k = drm_find_kernel(w->m, DRM_KERNEL_JACOBIAN, point);
  if (k < 0) return k;
  return impact_rows(w, 1, &k, &rows);
}

/* right model (model world) -> the left model by swap_permutation, then mirrored back into the
 * right model: q_new = S perm(q), the root at the old floating toe link, rates of the root zero */
int drm_walker_swap_map(drm_walker *w, const double *q, const double *qd, double *qn, double *qdn) {
  static const int perm[18] = {8, 7, 6, 5, 4, 3, 2, 1, 9, 10, 11, 15, 16, 17, 12, 13, 14, 18};
  const double *P;
  int i, st;
  if (!w || !q || !qd || !qn || !qdn) return DRM_ERR_NULL;
  /* qd is only copied: check it here (fuzz_walker: an Inf rate came back in qdn with DRM_OK) */
  if (!all_finite(NV, q) || !all_finite(NV, qd)) return DRM_ERR_NONFINITE;
  if ((st = eval_cached(w, &w->c_P, w->k_P, q, NULL, w->P)) != DRM_OK) return st;
  P = w->P;
  for (i = 0; i < 18; ++i) {
    qn[3 + i] = q[IQ(perm[i])];
    qdn[3 + i] = qd[IQ(perm[i])];
  }
  /* left model's root: ball_f - (0.13, +0.135, 0); then the mirror negates ty */
  qn[I_TX] = P[0 + 3 * w->pt_ball] - 0.13;
  qn[I_TY] = -(P[1 + 3 * w->pt_ball] - 0.135);
  qn[I_TZ] = P[2 + 3 * w->pt_ball];
  qdn[I_TX] = qdn[I_TY] = qdn[I_TZ] = 0.0;
  /* mirror: roll joints q10, q11 change sign */
  qn[IQ(10)] = -qn[IQ(10)];
  qn[IQ(11)] = -qn[IQ(11)];
  qdn[IQ(10)] = -qdn[IQ(10)];
  qdn[IQ(11)] = -qdn[IQ(11)];
  return DRM_OK;
}

/* x_s: the head's x now (true world: the mirror keeps x), the step target's base */
static int mark_head(drm_walker *w) {
  int st = eval_cached(w, &w->c_P, w->k_P, w->s.q, NULL, w->P);
  if (st != DRM_OK) return st;
  w->s.x_s = w->P[0 + 3 * w->pt_head];
  return DRM_OK;
}

/* the controller, sampled at the current state: tau = J_h^T K_p dp + tau_f5 + tau_w11 */
static int control(drm_walker *w) {
  const double *P = w->P;
  double dp[3], ph;
  int i, st;
  drm_walker_state *s = &w->s;
  if ((st = eval_cached(w, &w->c_P, w->k_P, s->q, NULL, w->P)) != DRM_OK) return st;
  if ((st = eval1(w, w->k_Jhead, s->q, NULL, w->J)) != DRM_OK) return st;
  if (w->p.target_mode == DRM_WALKER_TARGET_STEP)
    dp[0] = s->x_s + w->p.target_lead + w->p.v_d * (s->t - s->t1) - P[0 + 3 * w->pt_head];
  else
    dp[0] = w->p.head_x0 + w->p.v_d * s->t - P[0 + 3 * w->pt_head];
  dp[1] = (s->side ? -w->p.head_y : w->p.head_y) - P[1 + 3 * w->pt_head];
  dp[2] = w->p.head_z - P[2 + 3 * w->pt_head];
  for (i = 0; i < NV; ++i)
    s->tau[i] = w->J[0 + i * 6] * w->p.kp[0] * dp[0] + w->J[1 + i * 6] * w->p.kp[1] * dp[1] +
                w->J[2 + i * 6] * w->p.kp[2] * dp[2];
  /* passive: the root translations and the supporting toe joint */
  s->tau[I_TX] = s->tau[I_TY] = s->tau[I_TZ] = s->tau[I_Q1] = 0.0;
  ph = 2.0 * 3.14159265358979323846 * (s->t - s->t1) / w->p.period;
  s->tau[IQ(5)] += w->p.amp_f5 * cos(ph);
  /* +50 sin on right support; on left support -50 sin in left coordinates, which the mirror
   * (S = -1 on q11) turns into +50 sin in the model world's right coordinates */
  s->tau[IQ(11)] += w->p.amp_w11 * sin(ph);
  return DRM_OK;
}

static int refresh(drm_walker *w) {
  dyn_out o;
  int st = dynamics(w, w->s.q, w->s.qd, &o);
  if (st != DRM_OK) return st;
  memcpy(w->s.lambda, o.lambda, sizeof o.lambda);
  memcpy(w->s.lambda_heel, o.fheel, sizeof o.fheel);
  return energy(w, &w->s.energy);
}

/* plastic impact with explicit rows C (MAXC x NV, nc rows) on the current free coordinates:
 * q'+ = q'- - A^-1 C^T (C A^-1 C^T)^-1 C q'-, A = M_FF */
static int impact_C(drm_walker *w, const double *C, int nc) {
  int lk[NV], F[NV], nf = 0, i, j, a, st;
  double G[MAXC * MAXC], cv[MAXC], e0, e1;
  double *q = w->s.q, *qd = w->s.qd;
  locked_of(w->s.mode, lk);
  for (i = 0; i < NV; ++i)
    if (!lk[i]) F[nf++] = i;
  e0 = kinetic(w, q, qd, &st);
  if (st != DRM_OK) return st;
  for (j = 0; j < nf; ++j)
    for (i = 0; i < nf; ++i) w->A[i + j * nf] = w->M[F[i] + F[j] * NV];
  for (a = 0; a < nc; ++a)
    for (i = 0; i < nf; ++i) w->rhs[i + a * nf] = C[a + F[i] * MAXC];
  if ((st = lu_solve(nf, w->A, nc, w->rhs)) != DRM_OK) return st;
  for (a = 0; a < nc; ++a) {
    double s = 0.0;
    for (i = 0; i < nf; ++i) s += C[a + F[i] * MAXC] * qd[F[i]];
    cv[a] = s;
    for (j = 0; j < nc; ++j) {
      double gsum = 0.0;
      for (i = 0; i < nf; ++i) gsum += C[a + F[i] * MAXC] * w->rhs[i + j * nf];
      G[a + j * nc] = gsum;
    }
  }
  if ((st = lu_solve(nc, G, 1, cv)) != DRM_OK) return st;
  for (i = 0; i < nf; ++i) {
    double s = 0.0;
    for (a = 0; a < nc; ++a) s += w->rhs[i + a * nf] * cv[a];
    qd[F[i]] -= s;
  }
  e1 = kinetic(w, q, qd, &st);
  if (st != DRM_OK) return st;
  w->s.impact_loss += e0 - e1;
  return DRM_OK;
}

/* lock coordinates idx[0..n) with a plastic impact, on the current (still free) set */
static int impact_coords(drm_walker *w, const int *idx, int n) {
  double C[MAXC * NV];
  int a, i;
  memset(C, 0, sizeof C);
  for (a = 0; a < n; ++a)
    for (i = 0; i < NV; ++i) C[a + i * MAXC] = i == idx[a] ? 1.0 : 0.0;
  return impact_C(w, C, n);
}

static void enter_slip(drm_walker *w, const double *lam) {
  double n = sqrt(lam[0] * lam[0] + lam[1] * lam[1]);
  /* the foot starts to move against the friction force that sticking would have needed */
  if (n > 0.0) {
    w->u_slip[0] = -lam[0] / n;
    w->u_slip[1] = -lam[1] / n;
  } else {
    w->u_slip[0] = 1.0;
    w->u_slip[1] = 0.0;
  }
  w->s.mode = w->s.mode == DRM_WALKER_FLAT ? DRM_WALKER_SLIP_FLAT : DRM_WALKER_SLIP_TOE;
}

static int swap(drm_walker *w);

/* heel strike: plastic impact of the landing heel, then double support (or straight to the swap
 * if the landing foot's ball is already on the ground) */
static int heel_strike(drm_walker *w) {
  static const int rows[1] = {7};
  const double *P = w->P;
  int st, k = w->k_J[0];
  if ((st = impact_rows(w, 1, &k, rows)) != DRM_OK) return st;
  if ((st = eval_cached(w, &w->c_P, w->k_P, w->s.q, NULL, w->P)) != DRM_OK) return st;
  w->anchor[0] = P[0 + 3 * w->pt_heel];
  w->anchor[1] = P[1 + 3 * w->pt_heel];
  w->anchor[2] = 0.0;
  w->s.double_support = 1;
  log_event(w, DRM_WALKER_EV_HEEL_STRIKE);
  if (P[2 + 3 * w->pt_ball] <= 0.0) return swap(w);
  return DRM_OK;
}

/* landing foot flat: impact of its heel, ball and toe tip, then the support swap */
static int swap(drm_walker *w) {
  static const int rows[3] = {7, 4, 4};
  double qn[NV], qdn[NV], phi;
  int st;
  drm_walker_state *s = &w->s;
  if ((st = impact_rows(w, 3, w->k_J, rows)) != DRM_OK) return st;
  if ((st = drm_walker_swap_map(w, s->q, s->qd, qn, qdn)) != DRM_OK) return st;
  /* pitch of the landing toe link; the new root must be level, so it is snapped into q1 = 0 */
  phi = -s->q[IQ(1)] - s->q[IQ(2)] - s->q[IQ(3)] + s->q[IQ(4)] - s->q[IQ(5)] + s->q[IQ(6)] + s->q[IQ(7)] +
        s->q[IQ(8)];
  if (fabs(phi) > s->swap_snap) s->swap_snap = fabs(phi);
  if (fabs(qn[I_Q1]) > s->swap_snap) s->swap_snap = fabs(qn[I_Q1]);
  qn[I_Q1] = 0.0;
  qdn[I_Q1] = 0.0;
  qn[I_TZ] = 0.0;
  memcpy(s->q, qn, sizeof qn);
  memcpy(s->qd, qdn, sizeof qdn);
  s->mode = DRM_WALKER_FLAT;
  s->side ^= 1;
  s->steps += 1;
  s->t1 = s->t;
  s->double_support = 0;
  memcpy(s->q_swap, s->q, sizeof s->q);
  memcpy(s->qd_swap, s->qd, sizeof s->qd);
  log_event(w, DRM_WALKER_EV_SWAP);
  if ((st = mark_head(w)) != DRM_OK) return st;
  return control(w);
}

/* make the state's contact conditions consistent (after an event, a new control sample, reset) */
static int settle(drm_walker *w) {
  int it, st;
  dyn_out o;
  drm_walker_state *s = &w->s;
  for (it = 0; it < 8 && !s->fell; ++it) {
    if ((st = dynamics(w, s->q, s->qd, &o)) != DRM_OK) return st;
    if (o.lambda[2] < 0.0 && !s->double_support) {
      fall(w, DRM_WALKER_EV_LIFTOFF);
      break;
    }
    if (q1_locked(s->mode) && o.lambda[3] > 0.0) {
      s->mode = s->mode == DRM_WALKER_FLAT ? DRM_WALKER_TOE : DRM_WALKER_SLIP_TOE;
      log_event(w, DRM_WALKER_EV_TOE_OFF);
      continue;
    }
    if (!is_slip(s->mode) && w->p.mu * o.lambda[2] < sqrt(o.lambda[0] * o.lambda[0] + o.lambda[1] * o.lambda[1])) {
      enter_slip(w, o.lambda);
      log_event(w, DRM_WALKER_EV_SLIP);
      continue;
    }
    if (s->double_support && o.fheel[2] < 0.0) {
      s->double_support = 0;
      log_event(w, DRM_WALKER_EV_HEEL_LIFT);
      continue;
    }
    break;
  }
  return DRM_OK;
}

static int handle(drm_walker *w, int ev, const dyn_out *o) {
  drm_walker_state *s = &w->s;
  int st;
  switch (ev) {
  case G_LIFTOFF:
    if (s->double_support) {
      s->ds_unload_count++;
      log_event(w, DRM_WALKER_EV_DS_UNLOAD);
      return DRM_OK;
    }
    fall(w, DRM_WALKER_EV_LIFTOFF);
    return DRM_OK;
  case G_HEEL_UNLOAD:
    s->mode = s->mode == DRM_WALKER_FLAT ? DRM_WALKER_TOE : DRM_WALKER_SLIP_TOE;
    log_event(w, DRM_WALKER_EV_TOE_OFF);
    break;
  case G_HEEL_DOWN: {
    int idx = I_Q1;
    s->q[I_Q1] = 0.0;
    if ((st = impact_coords(w, &idx, 1)) != DRM_OK) return st;
    s->qd[I_Q1] = 0.0;
    s->mode = s->mode == DRM_WALKER_TOE ? DRM_WALKER_FLAT : DRM_WALKER_SLIP_FLAT;
    log_event(w, DRM_WALKER_EV_HEEL_DOWN);
    break;
  }
  case G_CONE:
    enter_slip(w, o->lambda);
    log_event(w, DRM_WALKER_EV_SLIP);
    break;
  case G_SLIP_STOP: {
    int idx[2] = {I_TX, I_TY};
    if ((st = impact_coords(w, idx, 2)) != DRM_OK) return st;
    s->qd[I_TX] = s->qd[I_TY] = 0.0;
    s->mode = s->mode == DRM_WALKER_SLIP_FLAT ? DRM_WALKER_FLAT : DRM_WALKER_TOE;
    log_event(w, DRM_WALKER_EV_STICK);
    break;
  }
  case G_HEEL_STRIKE:
    if ((st = heel_strike(w)) != DRM_OK) return st;
    break;
  case G_FOOT_FLAT:
    if ((st = swap(w)) != DRM_OK) return st;
    break;
  case G_DS_HEEL_LIFT:
    s->double_support = 0;
    log_event(w, DRM_WALKER_EV_HEEL_LIFT);
    break;
  case G_COLLAPSE:
    fall(w, DRM_WALKER_EV_COLLAPSE);
    return DRM_OK;
  default:
    return DRM_ERR_DOMAIN;
  }
  return settle(w);
}

static void pack(const drm_walker *w, double *x) {
  memcpy(x, w->s.q, sizeof w->s.q);
  memcpy(x + NV, w->s.qd, sizeof w->s.qd);
  x[2 * NV] = w->s.work_tau;
  x[2 * NV + 1] = w->s.work_damp;
  x[2 * NV + 2] = w->s.work_fric;
}

static void unpack(drm_walker *w, const double *x) {
  memcpy(w->s.q, x, sizeof w->s.q);
  memcpy(w->s.qd, x + NV, sizeof w->s.qd);
  w->s.work_tau = x[2 * NV];
  w->s.work_damp = x[2 * NV + 1];
  w->s.work_fric = x[2 * NV + 2];
}

/* a numerical failure inside the hybrid loop is reported as a fall, not an error; kernel and
 * argument errors are returned */
static int soft(drm_walker *w, int st) {
  if (st == DRM_ERR_NOT_SPD || st == DRM_ERR_NONFINITE) {
    fall(w, DRM_WALKER_EV_FAILURE);
    return DRM_OK;
  }
  return st;
}

/* priority when several event functions cross in the same bracket */
static const int ev_order[NEVF] = {G_COLLAPSE, G_LIFTOFF, G_FOOT_FLAT, G_HEEL_STRIKE, G_DS_HEEL_LIFT,
                                   G_HEEL_DOWN, G_HEEL_UNLOAD, G_CONE, G_SLIP_STOP};

int drm_walker_step(drm_walker *w) {
  drm_walker_state *s;
  double remaining, hsub;
  int st, nevents = 0, steps0;
  if (!w) return DRM_ERR_NULL;
  s = &w->s;
  steps0 = s->steps;
  s->n_ev = 0;
  if (s->fell) return DRM_OK;
  if ((st = control(w)) != DRM_OK) return soft(w, st);
  if ((st = settle(w)) != DRM_OK) return soft(w, st);
  remaining = w->p.dt_control;
  hsub = w->p.dt_control / (double)w->p.substeps;
  while (remaining > 1e-15 && !s->fell) {
    double x0[NX], x1[NX], g0[NEVF], g1[NEVF], hs = remaining < hsub * (1.0 + 1e-9) ? remaining : hsub;
    int a0[NEVF], a1[NEVF], cand[NEVF], nc = 0, i, ev = -1;
    dyn_out o;
    pack(w, x0);
    if ((st = events(w, x0, g0, a0, &o)) != DRM_OK) return soft(w, st);
    if ((st = advance(w, x0, hs, x1)) != DRM_OK) return soft(w, st);
    if ((st = events(w, x1, g1, a1, &o)) != DRM_OK) return soft(w, st);
    for (i = 0; i < NEVF; ++i) {
      cand[i] = a0[i] && a1[i] && g0[i] > 0.0 && g1[i] <= 0.0;
      nc += cand[i];
    }
    if (nc == 0) {
      unpack(w, x1);
      s->t += hs;
      remaining -= hs;
      continue;
    }
    {
      /* bisection on the RK4 step length from x0: the earliest crossing of any candidate */
      double lo = 0.0, hi = hs;
      while (hi - lo > w->p.t_event_tol) {
        double mid = 0.5 * (lo + hi), xm[NX], gm[NEVF];
        int am[NEVF], crossed = 0;
        /* a tolerance below the spacing of doubles near the crossing cannot be met: stop there */
        if (!(mid > lo && mid < hi)) break;
        if ((st = advance(w, x0, mid, xm)) != DRM_OK) return soft(w, st);
        if ((st = events(w, xm, gm, am, &o)) != DRM_OK) return soft(w, st);
        for (i = 0; i < NEVF; ++i)
          if (cand[i] && am[i] && gm[i] <= 0.0) crossed = 1;
        if (crossed)
          hi = mid;
        else
          lo = mid;
      }
      if ((st = advance(w, x0, hi, x1)) != DRM_OK) return soft(w, st);
      if ((st = events(w, x1, g1, a1, &o)) != DRM_OK) return soft(w, st);
      for (i = 0; i < NEVF && ev < 0; ++i)
        if (cand[ev_order[i]] && a1[ev_order[i]] && g1[ev_order[i]] <= 0.0) ev = ev_order[i];
      unpack(w, x1);
      s->t += hi;
      remaining -= hi;
      if (ev < 0) continue;
      if ((st = handle(w, ev, &o)) != DRM_OK) return soft(w, st);
      if (++nevents > MAX_EVENTS_PER_PERIOD) {
        fall(w, DRM_WALKER_EV_FAILURE);
        break;
      }
      if (w->p.resync_at_swap && s->steps != steps0) break; /* the period ends at the swap */
    }
  }
  if (!s->fell) {
    /* a state that ran away without overflowing (seen: |tx| ~ 1e12 m) is a numerical failure,
     * not a walk: no joint of this robot turns at 1000 rad/s */
    int i;
    for (i = 0; i < NV; ++i)
      if (fabs(s->qd[i]) > 1e3) {
        fall(w, DRM_WALKER_EV_FAILURE);
        break;
      }
  }
  if ((st = refresh(w)) != DRM_OK) return soft(w, st);
  return DRM_OK;
}

int drm_walker_reset(drm_walker *w, const double *q, const double *qd, int mode, int side) {
  int lk[NV], i, st;
  if (!w || !q || !qd) return DRM_ERR_NULL;
  if (mode < DRM_WALKER_FLAT || mode > DRM_WALKER_SLIP_TOE || (side != 0 && side != 1)) return DRM_ERR_DOMAIN;
  if (!all_finite(NV, q) || !all_finite(NV, qd)) return DRM_ERR_NONFINITE;
  memset(&w->s, 0, sizeof w->s);
  /* not needed (the kernels are pure, dynamics is keyed on all it reads), but a reset walker is
   * then a fresh one */
  cache_invalidate(w);
  memcpy(w->s.q, q, sizeof w->s.q);
  memcpy(w->s.qd, qd, sizeof w->s.qd);
  w->s.mode = mode;
  w->s.side = side;
  w->u_slip[0] = 1.0;
  w->u_slip[1] = 0.0;
  locked_of(mode, lk);
  for (i = 0; i < NV; ++i)
    if (lk[i]) w->s.qd[i] = 0.0;
  if ((st = mark_head(w)) != DRM_OK) return st;
  if ((st = control(w)) != DRM_OK) return st;
  if ((st = refresh(w)) != DRM_OK) return st;
  w->s.n_ev = 0;
  return DRM_OK;
}

int drm_walker_integrate_fixed(drm_walker *w, const double *tau, double duration, int nsteps) {
  int k, st;
  double x0[NX], x1[NX];
  if (!w || !tau) return DRM_ERR_NULL;
  if (nsteps < 1 || !isfinite(duration) || duration <= 0.0 || !all_finite(NV, tau)) return DRM_ERR_DOMAIN;
  memcpy(w->s.tau, tau, sizeof w->s.tau);
  for (k = 0; k < nsteps; ++k) {
    pack(w, x0);
    if ((st = advance(w, x0, duration / (double)nsteps, x1)) != DRM_OK) return st;
    unpack(w, x1);
    w->s.t += duration / (double)nsteps;
  }
  return refresh(w);
}

int drm_walker_get_state(const drm_walker *w, drm_walker_state *out) {
  if (!w || !out) return DRM_ERR_NULL;
  *out = w->s;
  return DRM_OK;
}

int drm_walker_points(drm_walker *w, double *P) {
  int st, k;
  if (!w || !P) return DRM_ERR_NULL;
  if ((st = eval_cached(w, &w->c_P, w->k_P, w->s.q, NULL, w->P)) != DRM_OK) return st;
  memcpy(P, w->P, sizeof(double) * 3u * (size_t)w->m->npoints);
  if (w->s.side)
    for (k = 0; k < w->m->npoints; ++k) P[1 + 3 * k] = -P[1 + 3 * k];
  return DRM_OK;
}
