/* drm_model.h: the read-only model tables that codegen writes (generated/<m>/<m>_model.c) and
 * the calls that evaluate their kernels with caller-owned workspace.
 *
 * Every matrix is dense and column-major, as CasADi emits it. All kernels take q (nv) [rad or m]
 * and, where named so, qd (nv) [rad/s or m/s]; their outputs are:
 *   MASS_MATRIX            M  (nv x nv) [kg m^2]
 *   BIAS                   h  (nv)      Coriolis and centrifugal forces [N m]
 *   GRAVITY                g  (nv)      [N m]
 *   POINT_POSITIONS        P  (3 x npoints) world positions of the named points [m]
 *   LINK_POSES             (12 x nv): column i = [p; R(:)] of joint i's child link, world frame
 *   COM                    c  (3) whole-body centre of mass, world [m]
 *   COM_JACOBIAN           Jc (3 x nv)
 *   COM_JACOBIAN_DOT_QDOT  (3)
 *   JACOBIAN               J  (6 x nv) of one point: rows [linear; angular], world-aligned axes
 *                          at the point (Pinocchio's LOCAL_WORLD_ALIGNED)
 *   JACOBIAN_DOT_QDOT      (6) J'q' of one point, same rows
 *   DYNAMICS               M, h, g and J (6 npoints x nv: every point's J stacked) in one call
 */
#ifndef DRM_MODEL_H
#define DRM_MODEL_H

#include <stddef.h>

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
  DRM_KERNEL_DYNAMICS = 10
};

typedef struct drm_kernel {
  const char *name;
  int kind;       /* enum drm_kernel_kind */
  int point;      /* named point index for per-point kernels, else -1 */
  int n_in;
  int n_out;
  drm_eval_fn eval;
  drm_work_fn work;
} drm_kernel;

typedef struct drm_model {
  const char *name;
  int nv;                          /* generalized coordinates */
  int npoints;                     /* named points */
  int nkernels;
  double total_mass;               /* [kg] */
  double gravity[3];               /* [m/s^2], world frame */
  const char *const *joint_names;  /* nv */
  const char *const *point_names;  /* npoints */
  const double *damping;           /* nv, D = diag(damping) [N m s/rad] */
  const drm_kernel *kernels;       /* nkernels */
  const char *description_sha256;  /* the description this was generated from */
} drm_model;

/* pointers carved from one caller-owned buffer; enough for any kernel of one model */
typedef struct drm_work {
  const double **arg;
  double **res;
  drm_int *iw;
  double *w;
  size_t sz_arg, sz_res, sz_iw, sz_w;
} drm_work;

/* bytes of buffer drm_work_init needs for model m (0 if m is invalid) */
size_t drm_work_size(const drm_model *m);
/* carve buf (nbytes, any alignment) into wk; DRM_ERR_WORKSPACE if nbytes is short */
int drm_work_init(drm_work *wk, const drm_model *m, void *buf, size_t nbytes);
/* index of the kernel of this kind (and point, for per-point kinds; else pass -1), or a negative
 * status (DRM_ERR_NOT_FOUND) */
int drm_find_kernel(const drm_model *m, int kind, int point);
/* index of the named point, or DRM_ERR_NOT_FOUND */
int drm_find_point(const drm_model *m, const char *name);
/* evaluate kernel k: in[0..n_in) and out[0..n_out) are dense column-major buffers of the sizes in
 * the table above; every input must be finite (DRM_ERR_NONFINITE otherwise) */
int drm_kernel_eval(const drm_model *m, drm_work *wk, int k, const double *const *in, double *const *out);
/* cffi-end */

#ifdef __cplusplus
}
#endif
#endif
