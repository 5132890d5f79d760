/* walker.h: the paper's walking humanoid (Sections IV-V) as a hybrid system on the extended,
 * right-support humanoid model (humanoid_r_ext: q = [tx, ty, tz, q1..q18], nv = 21).
 *
 * Formulation (docs/walker.md): constraints on the extended model. A contact state locks a set of
 * coordinates (their q is frozen, q' = q'' = 0) and the rest are integrated; the generalized force
 * that holds a locked coordinate, lambda = (M q'' + h + g + D q' - tau) on its row, is the ground's
 * reaction on it (tx, ty: friction at the toe, tz: normal force, q1: the heel's moment).
 * Left support is represented by its mirror image: the state always lives in the right-support
 * model's coordinates of the "model world", which is the true world reflected in y when
 * side == 1 (left support). See docs/walker.md for the exact maps.
 *
 * Caller-owned memory: drm_walker_size(model) bytes, carved by drm_walker_init. No malloc, no
 * globals, no printing. Statuses are enum drm_status (drm.h); a fall is not an error: it is
 * reported in drm_walker_state.fell / fall_reason.
 */
#ifndef DRM_WALKER_H
#define DRM_WALKER_H

#include <stddef.h>

#include "drm.h"

#ifdef __cplusplus
extern "C" {
#endif

/* cffi-begin */
#define DRM_WALKER_NV 21
#define DRM_WALKER_MAX_EVENTS 32

/* contact states of the supporting foot (the paper's Fig. 10, see docs/walker.md) */
enum drm_walker_mode {
  DRM_WALKER_FLAT = 0,      /* foot flat, sticking: tx, ty, tz, q1 locked (17 free) */
  DRM_WALKER_TOE = 1,       /* toe contact, sticking, heel off: tx, ty, tz locked (18 free) */
  DRM_WALKER_SLIP_FLAT = 2, /* foot flat, slipping: tz, q1 locked (19 free), Coulomb friction on tx, ty */
  DRM_WALKER_SLIP_TOE = 3   /* toe contact, slipping: tz locked (20 free) */
};

/* integrators (docs/walker.md) */
enum drm_walker_integrator {
  DRM_WALKER_RK4 = 0,  /* classical RK4, explicit: the damped waist mode needs steps < 0.1 ms */
  DRM_WALKER_EULER = 1 /* semi-implicit Euler, damping implicit: (M_FF + h D_F) dv = h (tau - h - g - D v),
                          q += h v_new; first order, stable at the 3 ms control period */
};

/* the head target's x_d(t) */
enum drm_walker_target {
  DRM_WALKER_TARGET_CLOCK = 0, /* x_d = head_x0 + v_d t: a target moving on the clock */
  DRM_WALKER_TARGET_STEP = 1   /* x_d = x_s + target_lead + v_d (t - t1), x_s the head's x at the last swap
                                  (or reset): restarted each step, like eqs. (26)-(27) */
};

/* events, as logged in drm_walker_state.ev_kind */
enum drm_walker_event {
  DRM_WALKER_EV_TOE_OFF = 1,      /* heel moment would pull: q1 unlocked (FLAT -> TOE) */
  DRM_WALKER_EV_HEEL_DOWN = 2,    /* supporting heel back on the ground (q1 -> 0): TOE -> FLAT, impact */
  DRM_WALKER_EV_SLIP = 3,         /* friction cone left: stick -> slip */
  DRM_WALKER_EV_STICK = 4,        /* slip velocity reached zero: slip -> stick */
  DRM_WALKER_EV_HEEL_STRIKE = 5,  /* floating heel reached the ground: impact, double support */
  DRM_WALKER_EV_SWAP = 6,         /* landing foot flat: impact, support swap, t1 reset */
  DRM_WALKER_EV_HEEL_LIFT = 7,    /* in double support the landing heel's normal force would pull */
  DRM_WALKER_EV_LIFTOFF = 8,      /* supporting normal force would pull: fall (unsupported) */
  DRM_WALKER_EV_COLLAPSE = 9,     /* head below params.head_min_z: fall */
  DRM_WALKER_EV_FAILURE = 10,     /* singular system, non-finite or runaway state (|q'| > 1e3), event storm: fall */
  DRM_WALKER_EV_DS_UNLOAD = 11    /* double support: old foot's normal force < 0 (kept, counted) */
};

typedef struct drm_walker_params {
  double kp[3];        /* K_p = diag(kp) on the head position error (x, y, z) [N/m] */
  double amp_f5;       /* tau_f5 amplitude [N m] (paper: 20) */
  double amp_w11;      /* tau_w11 amplitude [N m] (paper: 50; sign by support side) */
  double period;       /* [s] (paper: 1.85) */
  double mu;           /* Coulomb friction coefficient (paper: 0.7) */
  double dt_control;   /* zero-order-hold control period [s] (paper: 3e-3) */
  int substeps;        /* integrator steps per control period */
  int integrator;      /* enum drm_walker_integrator */
  double v_d;          /* head target's forward speed [m/s] */
  double head_x0;      /* head target x at t = 0 (true world) [m] */
  double head_z;       /* head target height [m] */
  double head_y;       /* head target y (true world) [m] */
  double head_min_z;   /* a head below this is a fall [m] */
  double baumgarte;    /* double support: heel drift stabilisation rate [1/s] */
  double t_event_tol;  /* event location: bracket width [s] */
  double strike_ahead; /* a heel strike counts only with the floating heel this far in front of the
                          supporting toe joint (ball_s) [m]; scuffing before that is ignored */
  /* the supporting toe joint's range (docs/walker.md, "The toe joint's range") */
  double k_toe;        /* supporting toe joint range: a passive stop, torque k_toe (toe_min - q1) on q1
                          while q1 < toe_min (heel lifted beyond the range) [N m/rad] */
  double toe_min;      /* [rad], <= 0 */
  /* the head target's forward coordinate x_d (docs/walker.md, "p_d(t)"), enum drm_walker_target */
  int target_mode;
  double target_lead;  /* DRM_WALKER_TARGET_STEP: the target's lead over the head at each swap [m] */
  int resync_at_swap;  /* 1: a control period ends at a support swap, so the sampling clock restarts at
                          t1 (each step then depends only on the state after its swap); 0: the 3 ms
                          grid runs on from t = 0 */
} drm_walker_params;

typedef struct drm_walker_state {
  double t;                       /* time [s] */
  double t1;                      /* time of the last support swap [s] */
  double x_s;                     /* head x (true world) at the last swap or reset [m] */
  double q_swap[DRM_WALKER_NV];   /* the state just after the last swap (impact and map applied), at
                                     t1: the Poincare section, exact whatever the sampling */
  double qd_swap[DRM_WALKER_NV];
  double q[DRM_WALKER_NV];        /* right-support model coordinates, model world */
  double qd[DRM_WALKER_NV];
  int mode;                       /* enum drm_walker_mode */
  int side;                       /* 0: right foot supports (model world = world); 1: left (mirrored) */
  int double_support;             /* 1 between heel strike and the landing foot flat */
  int steps;                      /* support swaps so far */
  int fell;                       /* 1 once a fall happened; the walker then refuses to step */
  int fall_reason;                /* enum drm_walker_event of the fall, 0 if none */
  double fall_t;
  int fall_mode;
  double lambda[4];               /* constraint forces on tx, ty, tz, q1 at t (friction x, y; normal; heel) */
  double lambda_heel[3];          /* double support: landing heel reaction (model world) [N] */
  double tau[DRM_WALKER_NV];      /* the torque held over the current control period */
  double energy;                  /* kinetic + potential [J] */
  double work_tau;                /* integral of tau . q' since reset [J] */
  double work_damp;               /* integral of q'^T D q' since reset (>= 0) [J] */
  double work_fric;               /* integral of friction power since reset (<= 0) [J] */
  double impact_loss;             /* kinetic energy removed by impacts since reset (>= 0) [J] */
  double swap_snap;               /* largest toe-joint snap applied at a swap [rad] */
  int n_ev;                       /* events in the last drm_walker_step */
  int ev_kind[DRM_WALKER_MAX_EVENTS];
  double ev_t[DRM_WALKER_MAX_EVENTS];
  int ev_mode[DRM_WALKER_MAX_EVENTS]; /* mode after the event */
  int ds_unload_count;
} drm_walker_state;

typedef struct drm_walker drm_walker;

/* the paper's parameters (K_p = diag(20, 290, 1100), 3 ms, mu 0.7, ...) and this model's choices where
 * the paper is silent (head target, landing margin 0.25 m, toe range: docs/walker.md) */
void drm_walker_default_params(drm_walker_params *p);
/* bytes drm_walker_init needs for model m (0 if m is not a 21-coordinate extended humanoid) */
size_t drm_walker_size(const drm_model *m);
/* carve buf (nbytes, any alignment) into a walker on model m (humanoid_r_ext) with params p;
 * *out points into buf */
int drm_walker_init(void *buf, size_t nbytes, const drm_model *m, const drm_walker_params *p, drm_walker **out);
/* start at q (21), qd (21) in the given mode and side, t = t1 = 0; locked rates are zeroed */
int drm_walker_reset(drm_walker *w, const double *q, const double *qd, int mode, int side);
/* one control period: sample the controller, integrate with event location; a fall stops the
 * period early and sets state.fell */
int drm_walker_step(drm_walker *w);
/* integrate the current mode with a fixed torque and no events for `duration` [s] in `nsteps` RK4
 * steps (for energy-balance tests) */
int drm_walker_integrate_fixed(drm_walker *w, const double *tau, double duration, int nsteps);
/* the state after the last call */
int drm_walker_get_state(const drm_walker *w, drm_walker_state *out);
/* world positions (true world, mirrored back when side == 1) of every named point: P (3 x npoints) */
int drm_walker_points(drm_walker *w, double *P);
/* plastic impact of the named point's linear rows on the current free coordinates: q' projected
 * so that the point's velocity is zero (exposed for tests); rows: bit mask of x=1, y=2, z=4 */
int drm_walker_impact(drm_walker *w, int point, int rows);
/* the support swap map as the walker applies it (exposed for tests): q, qd (21) in, qn, qdn out */
int drm_walker_swap_map(drm_walker *w, const double *q, const double *qd, double *qn, double *qdn);
/* cffi-end */

#ifdef __cplusplus
}
#endif
#endif
