/* nullspace_drmm.c: a null-space controller for the paper's 4-link arm that holds the hand
 * (link 4's tip, x y) still while climbing the gradient of link 2's DRMM (tip2, x y): the use
 * the paper suggests for DRM, reconfiguring so that link 2 gains dynamic manipulability while
 * the hand task is kept.
 *
 * Kinematic, per step (q in rad, positions in m, world frame, the arm in the x-y plane):
 *   g      = grad_q DRMM(q)               central differences, h = 1e-6 rad
 *   dq     = k (I - J4^+ J4) g            the gradient projected on the hand's null space,
 *                                         its length capped (0.01 rad, halved whenever a step
 *                                         would lower DRMM: that step is undone)
 *   q'     = q + dq
 *   q_next = q' + J4^+(q') (x0 - x4(q'))  a first-order correction of the hand's drift
 * where DRMM(q) = the product of the nonzero singular values of A_2 = J2 M^-1 (I - B^+ B),
 * B = J4 M^-1 (drm_drme_matrix + drm_ellipsoid_analyze), J2, J4 the (2 x 4) x y rows of the tips'
 * Jacobians, M (4 x 4) the inertia matrix. Every 25 steps it prints DRMM and the hand's drift
 * |x4(q) - x0|; it exits nonzero unless DRMM rose and the drift stayed below 1e-6 m throughout.
 *
 *   cc -std=c99 -O2 nullspace_drmm.c -I$PREFIX/include $PREFIX/lib/libdrmkernels.a -lm */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <drmkernels/linalg.h>
#include <drmkernels/manipulator_model.h>
#include <drmkernels/measures.h>

#define NV 4
#define STEPS 300
#define RTOL 1e-9
#define FD_STEP 1e-6
#define GAIN 0.05
#define MAX_STEP 0.01
#define DRIFT_LIMIT 1e-6

static const drm_model *const model = &drm_model_manipulator;

/* everything one evaluation needs: kernel indices, workspace, scratch */
typedef struct arm {
  drm_data wk;
  int kM, kJ2, kJ4, kP, tip4;
  double *work;
  size_t nwork;
} arm;

static int fail(const char *what, int st) {
  fprintf(stderr, "nullspace_drmm: %s: %s (status %d)\n", what, drm_status_message(st), st);
  return 1;
}

/* the x y rows of a point's 6 x NV Jacobian at q into J (2 x NV, column-major) */
static int task_jacobian(arm *a, int k, const double *q, double *J) {
  double F[6 * NV];
  const double *in[1];
  double *out[1];
  int j, st;
  in[0] = q;
  out[0] = F;
  if ((st = drm_kernel_eval(model, &a->wk, k, in, out)) != DRM_OK) return st;
  for (j = 0; j < NV; ++j) J[2 * j] = F[6 * j], J[2 * j + 1] = F[6 * j + 1];
  return DRM_OK;
}

/* the hand's position (x, y) [m] at q */
static int hand(arm *a, const double *q, double x[2]) {
  double P[3 * 8];
  const double *in[1];
  double *out[1];
  int st;
  in[0] = q;
  out[0] = P;
  if ((st = drm_kernel_eval(model, &a->wk, a->kP, in, out)) != DRM_OK) return st;
  x[0] = P[3 * a->tip4];
  x[1] = P[3 * a->tip4 + 1];
  return DRM_OK;
}

/* link 2's DRMM at q under the hand task */
static int drmm(arm *a, const double *q, double *value) {
  double M[NV * NV], J2[2 * NV], J4[2 * NV], A[2 * NV], s[2];
  const double *in[1];
  double *out[1];
  drm_ellipsoid e;
  int st;
  in[0] = q;
  out[0] = M;
  if ((st = drm_kernel_eval(model, &a->wk, a->kM, in, out)) != DRM_OK) return st;
  if ((st = task_jacobian(a, a->kJ2, q, J2)) != DRM_OK) return st;
  if ((st = task_jacobian(a, a->kJ4, q, J4)) != DRM_OK) return st;
  st = drm_drme_matrix(NV, 2, 2, M, J2, J4, NULL, NULL, NULL, RTOL, A, NULL, NULL, a->work, a->nwork);
  if (st != DRM_OK) return st;
  if ((st = drm_ellipsoid_analyze(2, NV, A, RTOL, s, NULL, &e, a->work, a->nwork)) != DRM_OK) return st;
  *value = e.measure;
  return DRM_OK;
}

static double norm2(const double x[2], const double y[2]) { return hypot(x[0] - y[0], x[1] - y[1]); }

int main(void) {
  arm a;
  /* the paper's posture family at q2 = 60 deg, q4 = 60 deg: q1 = -q2/2, q3 = -(q2 + q4)/2 */
  const double deg = 3.14159265358979323846 / 180.0;
  double q[NV] = {-30.0 * deg, 60.0 * deg, -60.0 * deg, 60.0 * deg};
  double x0[2], x[2], d0 = 0.0, d = 0.0, max_drift = 0.0, cap = MAX_STEP;
  size_t need[4], ndata;
  double *wbuf;
  int i, j, st, step, tip2;

  tip2 = drm_find_point(model, "tip2");
  a.tip4 = drm_find_point(model, "tip4");
  if (tip2 < 0 || a.tip4 < 0) return fail("points tip2 and tip4", tip2 < 0 ? tip2 : a.tip4);
  if (model->npoints > 8) return fail("more points than this example's buffers", DRM_ERR_DIM);
  a.kM = drm_find_kernel(model, DRM_KERNEL_MASS_MATRIX, -1);
  a.kJ2 = drm_find_kernel(model, DRM_KERNEL_JACOBIAN, tip2);
  a.kJ4 = drm_find_kernel(model, DRM_KERNEL_JACOBIAN, a.tip4);
  a.kP = drm_find_kernel(model, DRM_KERNEL_POINT_POSITIONS, -1);
  if (a.kM < 0 || a.kJ2 < 0 || a.kJ4 < 0 || a.kP < 0) return fail("kernels", DRM_ERR_NOT_FOUND);
  ndata = drm_data_work_size(model);
  wbuf = malloc(ndata * sizeof(double));
  if (wbuf == NULL) return fail("malloc", 0);
  if ((st = drm_data_init(&a.wk, model, wbuf, ndata)) != DRM_OK) return fail("drm_data_init", st);
  /* one scratch buffer, as long as the longest of the calls' work queries */
  need[0] = drm_drme_work_size(NV, 2, 2);
  need[1] = drm_ellipsoid_work_size(2, NV);
  need[2] = drm_pinv_work_size(2, NV);
  need[3] = drm_nullspace_projector_work_size(2, NV);
  a.nwork = 0;
  for (i = 0; i < 4; ++i)
    if (need[i] > a.nwork) a.nwork = need[i];
  a.work = malloc(a.nwork * sizeof(double));
  if (a.work == NULL) return fail("malloc", 0);

  if ((st = hand(&a, q, x0)) != DRM_OK) return fail("hand", st);
  if ((st = drmm(&a, q, &d0)) != DRM_OK) return fail("drmm", st);
  d = d0;
  printf("nullspace_drmm: model %s, hand = tip4 at (%.6f, %.6f) m, measured link = tip2 (x y)\n", model->name, x0[0],
         x0[1]);
  printf("%5s %12s %12s   q [deg]\n", "step", "DRMM", "drift [m]");
  printf("%5d %12.6f %12.3e   %7.2f %7.2f %7.2f %7.2f\n", 0, d0, 0.0, q[0] / deg, q[1] / deg, q[2] / deg, q[3] / deg);
  for (step = 1; step <= STEPS; ++step) {
    double g[NV], J4[2 * NV], J4p[NV * 2], N[NV * NV], dq[NV], len = 0.0, e[2], q_prev[NV], d_prev = d;
    int rank;
    /* the gradient of DRMM by central differences */
    for (j = 0; j < NV; ++j) {
      double qp[NV], fp, fm;
      memcpy(qp, q, sizeof q);
      qp[j] = q[j] + FD_STEP;
      if ((st = drmm(&a, qp, &fp)) != DRM_OK) return fail("drmm", st);
      qp[j] = q[j] - FD_STEP;
      if ((st = drmm(&a, qp, &fm)) != DRM_OK) return fail("drmm", st);
      g[j] = (fp - fm) / (2.0 * FD_STEP);
    }
    /* project it on the hand's null space: dq = k N g, capped */
    if ((st = task_jacobian(&a, a.kJ4, q, J4)) != DRM_OK) return fail("J4", st);
    st = drm_nullspace_projector(2, NV, J4, RTOL, N, &rank, a.work, a.nwork);
    if (st != DRM_OK) return fail("drm_nullspace_projector", st);
    for (i = 0; i < NV; ++i) {
      dq[i] = 0.0;
      for (j = 0; j < NV; ++j) dq[i] += GAIN * N[i + NV * j] * g[j];
      len += dq[i] * dq[i];
    }
    len = sqrt(len);
    if (len < 1e-12) break; /* a stationary point of DRMM on the hand's self-motion manifold */
    memcpy(q_prev, q, sizeof q);
    for (i = 0; i < NV; ++i) q[i] += dq[i] * (len > cap ? cap / len : 1.0);
    /* the first-order correction of the hand's drift at the new posture */
    if ((st = hand(&a, q, x)) != DRM_OK) return fail("hand", st);
    if ((st = task_jacobian(&a, a.kJ4, q, J4)) != DRM_OK) return fail("J4", st);
    if ((st = drm_pinv(2, NV, J4, RTOL, J4p, &rank, a.work, a.nwork)) != DRM_OK) return fail("drm_pinv", st);
    e[0] = x0[0] - x[0];
    e[1] = x0[1] - x[1];
    for (i = 0; i < NV; ++i) q[i] += J4p[i] * e[0] + J4p[i + NV] * e[1];
    if ((st = hand(&a, q, x)) != DRM_OK) return fail("hand", st);
    if (norm2(x, x0) > max_drift) max_drift = norm2(x, x0);
    if ((st = drmm(&a, q, &d)) != DRM_OK) return fail("drmm", st);
    if (d < d_prev) { /* past the crest: undo the step, shorten the next */
      memcpy(q, q_prev, sizeof q);
      d = d_prev;
      cap *= 0.5;
      if (cap < 1e-7) break;
    }
    if (step % 25 == 0)
      printf("%5d %12.6f %12.3e   %7.2f %7.2f %7.2f %7.2f\n", step, d, norm2(x, x0), q[0] / deg, q[1] / deg, q[2] / deg,
             q[3] / deg);
  }
  printf("DRMM %.6f -> %.6f (%+.1f%%), max hand drift %.3e m over %d steps (limit %.0e m)\n", d0, d,
         100.0 * (d - d0) / d0, max_drift, step > STEPS ? STEPS : step, DRIFT_LIMIT);
  free(a.work);
  free(wbuf);
  if (!(d > d0)) {
    fprintf(stderr, "nullspace_drmm: DRMM did not rise\n");
    return 2;
  }
  if (!(max_drift < DRIFT_LIMIT)) {
    fprintf(stderr, "nullspace_drmm: the hand drifted %.3e m >= %.0e m\n", max_drift, DRIFT_LIMIT);
    return 3;
  }
  printf("ok: DRMM rose while the hand stayed within %.0e m\n", DRIFT_LIMIT);
  return 0;
}
