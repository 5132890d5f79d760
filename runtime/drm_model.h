/* drm_model.h: the read-only model tables that codegen writes (generated/<m>/<m>_model.c) and
 * the calls that evaluate their kernels with caller-owned workspace.
 *
 * Layout: every matrix is dense and column-major, as CasADi emits it: element (i, j) of an
 * (r x c) output is out[i + j r]. Frame: the model's world frame, fixed to the base (the arm: the
 * x-y plane, gravity -y; the humanoids: z up, gravity -z; m->gravity says which). Units: SI,
 * with revolute coordinates in rad (a prismatic one, like the extended humanoid's base
 * translations, in m; the units below then read N for N m, kg m for kg m^2 and so on).
 *
 * Kernel inputs: in[0] = q (nv) [rad]; kernels marked (q, qd) also take in[1] = qd (nv) [rad/s];
 * MASS_JACOBIANS_DIR and MASS_JACOBIANS_ADJ take the other inputs their line below says.
 * Kernel outputs, out[i] for i in 0..n_out-1, each of exactly this many doubles:
 *   MASS_MATRIX            (q)     M  (nv x nv) joint-space inertia, symmetric positive definite
 *                                     [kg m^2]
 *   BIAS                   (q, qd) h  (nv) Coriolis and centrifugal forces [N m]
 *   GRAVITY                (q)     g  (nv) gravity forces [N m]; the dynamics are
 *                                     M q'' + h + g + D q' = tau, D = diag(damping)
 *   POINT_POSITIONS        (q)     P  (3 x npoints) column i = world position of point i [m]
 *   LINK_POSES             (q)        (12 x nv) column i = [p (3) [m]; R (9), column-major] of
 *                                     joint i's child link: its world position and the rotation
 *                                     from link to world axes
 *   COM                    (q)     c  (3) whole-body centre of mass, world [m]
 *   COM_JACOBIAN           (q)     Jc (3 x nv) dc/dq [m/rad], world axes
 *   COM_JACOBIAN_DOT_QDOT  (q, qd)    (3) Jc' q' [m/s^2], world axes
 *   JACOBIAN               (q)     J  (6 x nv) of one point: rows 0..2 the point's linear
 *                                     velocity [m/s per rad/s], rows 3..5 its link's angular
 *                                     velocity [rad/s per rad/s], both in world-aligned axes at
 *                                     the point (Pinocchio's LOCAL_WORLD_ALIGNED)
 *   JACOBIAN_DOT_QDOT      (q, qd)    (6) J' q' of one point, same rows [m/s^2; rad/s^2]
 *   DYNAMICS               (q, qd)    out[0] M (nv x nv), out[1] h (nv), out[2] g (nv),
 *                                     out[3] J (6 npoints x nv): rows 6i..6i+5 are point i's J
 *   MASS_JACOBIANS         (q)        out[0] M (nv x nv), out[1] J (6 npoints x nv) as above
 *   JACOBIANS              (q)        out[0] J (6 npoints x nv): every point's JACOBIAN stacked, one call
 *   MASS_BIAS_GRAVITY      (q, qd)    out[0] M (nv x nv), out[1] h (nv), out[2] g (nv): the three in
 *                                     one call, each the same doubles as its own kernel's
 *   CONTACT_DYNAMICS       (q, qd)    a walker's time step (models with a walker table, walker.h): out[0]
 *                                     M, out[1] h, out[2] g as above, out[3] P (3 x nc) the positions of
 *                                     the table's nc contact points, out[4] J (3 nc x nv): rows 3i..3i+2
 *                                     their linear Jacobians; the kernel's `point` field holds nc
 *   MASS_JACOBIANS_DIR     (q, v)     forward mode along a direction v (nv) [rad]: out[0] dM[v] (nv x nv)
 *                                     = sum_k v_k dM/dq_k [kg m^2 per rad], out[1] dJ[v] (6 npoints x nv)
 *                                     the same of MASS_JACOBIANS' J; v = e_k gives dM/dq_k and dJ/dq_k
 *   MASS_JACOBIANS_ADJ     (q, Mbar, Jbar) reverse mode: in[1] Mbar (nv x nv), in[2] Jbar (6 npoints
 *                                     x nv) any weights; out[0] g (nv), g_k = <Mbar, dM/dq_k> +
 *                                     <Jbar, dJ/dq_k> (<X, Y> = sum of X_ab Y_ab): the gradient of a
 *                                     scalar of M and J, given its partial derivatives, in one call.
 *                                     Both are optional (a model's notes["gradient_kernels"])
 *
 * Tree-backed models: a kernel entry whose eval and work are both NULL is evaluated by
 * runtime/tree.c's loops, drm_tree_kernel(m->loops->tree, m->loops->points, m->loops->coupling,
 * kind, point, ...), with the same checks and statuses as a CasADi kernel through drm_kernel_eval
 * and the rest. So a table built at run time, its robot's constants in memory (the drm_tree of
 * runtime/tree.h), is evaluated with no code of its own (bindings/_tree_model.py builds one from a
 * URDF). Such an entry's n_in and n_out must be its kind's (drm_tree_kernel_arity: any kind above
 * but CONTACT_DYNAMICS and MASS_JACOBIANS_ADJ), a per-point kind's point in 0..npoints-1, and the
 * loops' tables those of this model: m->nv coordinates (the coupling's nv, or the tree's joints
 * without one) and m->npoints points; otherwise, or on a model whose loops is NULL (and for an
 * entry with one of eval and work NULL), the table is broken: DRM_ERR_KERNEL. The loops' own
 * refusal at evaluation comes back as it is: DRM_ERR_DOMAIN for the centre of mass of a model
 * without mass (a kinematics-only robot).
 */
#ifndef DRM_MODEL_H
#define DRM_MODEL_H

#include <stddef.h>

#include "status.h"

#ifdef __cplusplus
extern "C" {
#endif

/* cffi-begin */
/* CasADi's default casadi_int; the generated tables fail to compile if it differs */
typedef long long drm_int;
typedef int (*drm_eval_fn)(const double **arg, double **res, drm_int *iw, double *w, int mem);
typedef int (*drm_work_fn)(drm_int *sz_arg, drm_int *sz_res, drm_int *sz_iw, drm_int *sz_w);

enum drm_kernel_kind {
  DRM_KERNEL_MASS_MATRIX = 0,
  DRM_KERNEL_BIAS = 1,
  DRM_KERNEL_GRAVITY = 2,
  DRM_KERNEL_POINT_POSITIONS = 3,
  DRM_KERNEL_LINK_POSES = 4,
  DRM_KERNEL_COM = 5,
  DRM_KERNEL_COM_JACOBIAN = 6,
  DRM_KERNEL_COM_JACOBIAN_DOT_QDOT = 7,
  DRM_KERNEL_JACOBIAN = 8,
  DRM_KERNEL_JACOBIAN_DOT_QDOT = 9,
  DRM_KERNEL_DYNAMICS = 10,
  DRM_KERNEL_MASS_JACOBIANS = 11,
  DRM_KERNEL_JACOBIANS = 12,
  DRM_KERNEL_MASS_BIAS_GRAVITY = 13,
  DRM_KERNEL_CONTACT_DYNAMICS = 14,
  DRM_KERNEL_MASS_JACOBIANS_DIR = 15,
  DRM_KERNEL_MASS_JACOBIANS_ADJ = 16
};

typedef struct drm_kernel {
  const char *name;    /* <model>_<quantity>, CasADi's function name */
  int kind;            /* enum drm_kernel_kind */
  int point;           /* named point index for per-point kernels (JACOBIAN, JACOBIAN_DOT_QDOT); the number
                          of contact points for CONTACT_DYNAMICS; else -1 */
  int n_in;            /* inputs: 1 (q) or 2 (q, qd), each (nv); MASS_JACOBIANS_ADJ: 3, sized as below */
  int n_out;           /* outputs, sized as in the table above */
  drm_eval_fn eval;    /* CasADi's entry point; call it through drm_kernel_eval (NULL with work: the loops') */
  drm_work_fn work;    /* CasADi's work-size query */
} drm_kernel;

/* the loops' tables of a tree-backed model (runtime/tree.h defines them; declared here so that this
 * header needs no other): its kernels with NULL eval and work are drm_tree_kernel on them */
struct drm_tree;
struct drm_tree_points;
struct drm_tree_coupling;
typedef struct drm_model_loops {
  const struct drm_tree *tree;              /* the rigid-body tree */
  const struct drm_tree_points *points;     /* its named points: the model's, in point order */
  const struct drm_tree_coupling *coupling; /* the coordinates of a tree with mimic joints; NULL: the
                                               tree's joints are the coordinates */
} drm_model_loops;

typedef struct drm_model {
  const char *name;
  int nv;                          /* generalized coordinates */
  int npoints;                     /* named points */
  int nkernels;
  double total_mass;               /* [kg] */
  double gravity[3];               /* [m/s^2], world frame */
  const char *const *joint_names;  /* nv, in coordinate order */
  const char *const *point_names;  /* npoints, in point order (drm_find_point) */
  const double *damping;           /* nv, D = diag(damping) [N m s/rad] */
  const drm_kernel *kernels;       /* nkernels */
  const char *description_sha256;  /* the description this was generated from */
  const double *lower;             /* nv, each joint's range [rad, or m for a prismatic one]: lower */
  const double *upper;             /* nv, upper; -HUGE_VAL / HUGE_VAL on an unlimited side */
  const drm_model_loops *loops;    /* the tables the loops evaluate the NULL-eval kernels on (see the
                                      top of this header); NULL: every kernel is CasADi's */
} drm_model;

/* a model's mutable data: pointers carved from one caller-owned work buffer of
 * drm_data_work_size(m) doubles, enough for any kernel of model m. Fill it with drm_data_init,
 * never by hand. One per thread: kernels write their scratch into it. */
typedef struct drm_data {
  const double **arg;
  double **res;
  drm_int *iw;
  double *w;
  size_t sz_arg, sz_res, sz_iw, sz_w;
} drm_data;

/* doubles of work drm_data_init needs for model m, alignment slack included (0 if m or one of
 * its kernels is invalid); constant for a model: query it once at set-up */
size_t drm_data_work_size(const drm_model *m);
/* carve work (nwork doubles; it must outlive wk) into wk; DRM_ERR_WORKSPACE if nwork is short,
 * DRM_ERR_DIM or DRM_ERR_KERNEL for a broken table */
int drm_data_init(drm_data *wk, const drm_model *m, double *work, size_t nwork);
/* index of the kernel of this kind (and point, 0..npoints-1, for per-point kinds; else pass -1),
 * or a negative status (DRM_ERR_NOT_FOUND); constant for a model: look it up once at set-up */
int drm_find_kernel(const drm_model *m, int kind, int point);
/* index (0..npoints-1) of the point named `name` (NUL-terminated, exact match), or
 * DRM_ERR_NOT_FOUND */
int drm_find_point(const drm_model *m, const char *name);
/* evaluate kernel k of model m with workspace wk (from drm_data_init for m): in[0..n_in) are the
 * inputs, (nv) each (MASS_JACOBIANS_ADJ's as the table above says); out[0..n_out) the outputs, dense column-major, of exactly the sizes in the
 * table above (none may be NULL or overlap an input). Every input must be finite
 * (DRM_ERR_NONFINITE otherwise); every output is finite on DRM_OK: a kernel that yields Inf or NaN
 * from finite input (overflow, as with |qd| ~ 1e200) gives DRM_ERR_OVERFLOW. No allocation, no
 * globals: safe to call from several threads, each with its own wk and outputs. */
int drm_kernel_eval(const drm_model *m, drm_data *wk, int k, const double *const *in, double *const *out);
/* doubles of output i (0..n_out-1) of kernel k at one configuration, as the table above gives
 * them (0 for a bad m, k or i, or a kind the runtime does not know) */
size_t drm_kernel_out_count(const drm_model *m, int k, int i);
/* drm_kernel_eval at count configurations (count >= 0; 0 does nothing), one loop, one wk:
 * in[i] (count x len), row c = configuration c's input i: len doubles at in[i] + c len, len = nv
 * (MASS_JACOBIANS_ADJ's weights: nv nv and 6 npoints nv, as the table above says);
 * out[i] (count blocks of drm_kernel_out_count(m, k, i) doubles): block c, at
 *   out[i] + c drm_kernel_out_count(m, k, i), is configuration c's output i, laid out (dense,
 *   column-major) as drm_kernel_eval writes it.
 * Every pointer must be non-NULL, also for count = 0. No output buffer (all count blocks) may
 * overlap an input's or another output's: DRM_ERR_OVERLAP. A failure at a configuration (non-finite
 * input, overflow) stops the loop and returns its status with *failed_at (may be NULL) set to it
 * (-1 on success or an error before the first configuration); the blocks before it are written.
 * Thread safety as drm_kernel_eval: one wk per concurrent caller. */
int drm_kernel_eval_batch(const drm_model *m, drm_data *wk, int k, int count, const double *const *in,
                          double *const *out, int *failed_at);
/* cffi-end */

#ifdef __cplusplus
}
#endif
#endif
