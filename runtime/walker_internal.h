/* walker_internal.h: the walker's private state and the calls its files share. Not part of the
 * API. The files, and whom each calls: the calls go one way (no file calls one that calls it
 * back), so each file reads with only those below it in mind.
 *
 *   walker.c          the public API (walker.h), the parameters and their checks
 *                       -> walker_step.c, walker_control.c, walker_contact.c (contact law only)
 *   walker_step.c     one time step, the energy ledger, the contact states and events, the support
 *                     swap and its relabelling (walker__swap_map)
 *                       -> walker_control.c (x_s after a swap), walker_contact.c
 *   walker_control.c  the paper's controller (eqs. 25-27) and the step target's base x_s
 *                       -> none of them
 *   walker_contact.c  the contact problem: its rows, the Delassus matrix, Gauss-Seidel, one
 *                     group's exact law
 *                       -> none of them
 *
 * walker__eval1 below is inline, so that it ties no two of them together. */
#ifndef DRM_WALKER_INTERNAL_H
#define DRM_WALKER_INTERNAL_H

#include "walker.h"

#define WNV DRM_WALKER_MAX_NV
#define WNC DRM_WALKER_MAX_CONTACTS
/* constraint rows of one step: at most three a foot contact point (x, y, z), one a joint stop */
#define WROWS (3 * WNC + 2 * WNV)

/* points of one foot that share tangential rows: at most heel, ball and toe tip */
#define WGROUP 3

/* one block of the contact problem: a group of one foot's contact points (2 + npts rows: the
 * shared x and y, then each point's normal z) or a joint stop (1 row, the coordinate's direction
 * away from the stop) */
typedef struct walker_block {
  int kind;             /* 0 contact group, 1 stop */
  int foot;             /* group: 0 supporting, 1 floating */
  int npts;             /* group: its points */
  int contact[WGROUP];  /* group: their contact indices */
  double gap[WGROUP];   /* group: their heights [m]; stop: the distance inside the range [rad or m] */
  int index;            /* stop: the coordinate */
  int sign;             /* stop: +1 a lower stop, -1 an upper one */
  int row;              /* its first row */
  int nrows;
} walker_block;

/* the contact problem of one step: u = W p + b, b = J v_free + the gap terms */
typedef struct walker_problem {
  int nb, nr;
  walker_block blk[WNC + 2 * WNV];
  double J[WROWS * WNV];  /* (nr x nv) the rows, column-major with leading dimension WROWS */
  double W[WROWS * WROWS];/* (nr x nr) J A^-1 J^T, leading dimension WROWS */
  double b[WROWS];        /* free velocities of the rows plus the gap terms */
  double ufree[WROWS];    /* free velocities alone */
  double gap_term[WROWS]; /* the gap terms alone (normal rows) */
  double p[WROWS];        /* impulses */
  int iters;              /* sweeps, restarts included */
  double change;          /* the last sweep's largest change of a row's velocity [m/s] */
  int restarted;          /* 1: the sweeps from the warm start did not converge, started again from 0 */
  int relaxed;            /* 1: solved on the convex relaxation (the fallback) */
  int local_fail;         /* group solves that found no solution of the exact law */
  int converged;
} walker_problem;

struct drm_walker {
  const drm_walker_model *wm;
  const drm_model *m;
  drm_walker_params p;
  drm_walker_state s;
  drm_data wk;
  int nv, np, nc;
  int k_mhg, k_step, k_P, k_com, k_poses, k_Jhead, k_Jswap;
  int knee_s, ankle_s; /* the supporting leg's knee and ankle: the floating ones' swap sources */
  double h;            /* time step [s] */
  /* kernel outputs at the current state */
  double M[WNV * WNV], hb[WNV], g[WNV];
  double *P;    /* (3 x np) every named point, when asked for */
  double Pc[3 * WNC];       /* (3 x nc) the contact points at the current step's state */
  double Jc[3 * WNC * WNV]; /* (3 nc x nv) their linear Jacobians */
  double *poses;/* (12 x nv) */
  double J6[6 * WNV];
  /* scratch of one step */
  double L[WNV * WNV], vfree[WNV], f[WNV], Y[WNV * WROWS];
  walker_problem pr;
  /* the last step's impulses, the next step's first guess (warm start) */
  double warm_c[WNC][3], warm_lo[WNV], warm_hi[WNV];
  unsigned prev_load, prev_slip;
  int prev_stop[WNV];
  int flight;
  int swing_air; /* the floating foot has left the ground since the last swap */
  /* the control period's single-joint torques by source (the rest of s.tau is eq. 25's):
   * src_tau[k] on coordinate src_joint[k], for k in (HIP, WAIST, SWING_KNEE, SWING_ANKLE, BALANCE,
   * LEVEL_FOOT) */
  double src_tau[DRM_WALKER_NSRC];
  int src_joint[DRM_WALKER_NSRC];
};

/* the torque sources that hold a torque on one joint, src_tau[k] on src_joint[k]: every source
 * but eq. (25)'s task torque (the rest of s.tau) and the two springs (applied in the step) */
static inline int walker__one_joint_source(int k) {
  return k != DRM_WALKER_SRC_TASK && k != DRM_WALKER_SRC_ANKLE_SPRING && k != DRM_WALKER_SRC_TRUNK_SPRING;
}

/* walker_contact.c: build the rows and the Delassus matrix W (from the Cholesky factor L of
 * A = M + h D, and vfree) and solve the contact problem by Gauss-Seidel; returns a status */
int walker__contact_rows(drm_walker *w, int group); /* group: 0 one block per point (the fallback) */
int walker__contact_solve(drm_walker *w);
/* the free velocity v_free = A^-1 (M v + h f) into w->vfree, A = M + h D factored into w->L */
int walker__free_velocity(drm_walker *w, const double *v);
/* v = v_free + A^-1 J^T p */
void walker__apply_impulses(drm_walker *w, double *v);
/* exact solution of one group's Coulomb problem u = W p + b over its 2 + k rows (x, y, then the k
 * normals; W at leading dimension ld): 1, or 0 if none was found (p = 0 then) */
int walker__group(int k, const double *W, int ld, const double *b, double mu, double *p);

/* one input, one output of kernel k at q: the calls that need no qd */
static inline int walker__eval1(drm_walker *w, int k, const double *q, double *out0) {
  const double *in[1];
  double *out[1];
  in[0] = q;
  out[0] = out0;
  return drm_kernel_eval(w->m, &w->wk, k, in, out);
}

/* walker_step.c */
int walker__eval_state(drm_walker *w, const double *q, const double *qd); /* M, h, g, Pc, Jc at (q, qd) */
int walker__step(drm_walker *w, int swaps);  /* one time step; swaps: 1 to apply the swap rule */
int walker__refresh(drm_walker *w);          /* energy and the period's statistics at the current state */
double walker__energy(drm_walker *w, const double *q, const double *qd, int *st);
void walker__log(drm_walker *w, int kind, int arg);
void walker__fall(drm_walker *w, int reason);
/* drm_walker_swap_map without its NULL checks (walker.h says what it does) */
int walker__swap_map(drm_walker *w, const double *q, const double *qd, double *qn, double *qdn);

/* walker_control.c */
int walker__control(drm_walker *w);   /* sample the controller at the current state into s.tau */
int walker__mark_head(drm_walker *w); /* s.x_s = the head's x now */

#endif
