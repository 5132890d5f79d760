/* visual_lifting.c: the paper's visual-lifting torque law on the humanoid, in a 1 kHz loop.
 *
 *   tau_h = J_h^T K_p (p_d - p_h),   K_p = diag(20, 290, 1100) [N/m]
 *
 * p_h is the head point's world position [m] (POINT_POSITIONS kernel), J_h the linear rows 0..2
 * of its 6 x nv Jacobian (JACOBIAN kernel, world-aligned axes at the head), p_d a fixed target
 * 5 cm above the head's initial position (above = against gravity), tau_h (nv) the joint torques
 * [N m] that pull the head towards p_d. The loop runs 10 s of simulated time at 1 kHz, as fast
 * as the machine goes, along a scripted sway of every joint; each cycle is timed (evaluate both
 * kernels, form the torque) and the median, 99th percentile and worst cost are printed.
 *
 * The model is chosen at compile time (default humanoid_r_toe, the paper's 18-DOF model):
 *   cc -std=c99 -O2 -DDRM_EXAMPLE_MODEL=humanoid_r_toe visual_lifting.c \
 *      -I$PREFIX/include $PREFIX/lib/libdrmkernels.a -lm
 * Only the model's table is named; the head is found by name, the kernels by kind.
 * Memory: every buffer is allocated once before the loop; the loop itself allocates nothing. */
#define _POSIX_C_SOURCE 199309L
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include <drmkernels/drm_model.h>

#ifndef DRM_EXAMPLE_MODEL
#define DRM_EXAMPLE_MODEL humanoid_r_toe
#endif
#define STR(x) #x
#define XSTR(x) STR(x)
#define CAT(a, b) a##b
#define XCAT(a, b) CAT(a, b)
/* <drmkernels/<model>_model.h>, spelled without spaces so the string is the path */
#include XSTR(drmkernels/XCAT(DRM_EXAMPLE_MODEL,_model).h)
#define MODEL (&XCAT(drm_model_, DRM_EXAMPLE_MODEL))

#define RATE_HZ 1000
#define SECONDS 10
#define CYCLES (RATE_HZ * SECONDS)

static long long now_ns(void) {
  struct timespec t;
  clock_gettime(CLOCK_MONOTONIC, &t);
  return (long long)t.tv_sec * 1000000000LL + t.tv_nsec;
}

static int cmp_ll(const void *a, const void *b) {
  long long x = *(const long long *)a, y = *(const long long *)b;
  return (x > y) - (x < y);
}

static int fail(const char *what, int st) {
  fprintf(stderr, "visual_lifting: %s: %s (status %d)\n", what, drm_status_message(st), st);
  return 1;
}

int main(void) {
  const drm_model *m = MODEL;
  const double Kp[3] = {20.0, 290.0, 1100.0}; /* [N/m], world x, y, z */
  const double dt = 1.0 / RATE_HZ;
  int nv = m->nv, head, kP, kJ, st, c, i, j;
  double *q, *P, *J, *tau, pd[3], up[3], gnorm, tau_norm_max = 0.0;
  long long *cost, t0, total;
  size_t ndata;
  double *buf;
  drm_data wk;
  const double *in[1];
  double *out[1];

  /* set-up: find the head and the two kernels, carve the workspace, allocate the buffers */
  head = drm_find_point(m, "head");
  if (head < 0) return fail("the model has no point named head", head);
  kP = drm_find_kernel(m, DRM_KERNEL_POINT_POSITIONS, -1);
  if (kP < 0) return fail("point positions kernel", kP);
  kJ = drm_find_kernel(m, DRM_KERNEL_JACOBIAN, head);
  if (kJ < 0) return fail("head Jacobian kernel", kJ);
  ndata = drm_data_work_size(m);
  buf = malloc(ndata * sizeof(double));
  q = calloc((size_t)nv, sizeof *q);
  P = calloc(3 * (size_t)m->npoints, sizeof *P); /* 3 x npoints, column-major */
  J = calloc(6 * (size_t)nv, sizeof *J);         /* 6 x nv, column-major: J[r + 6 j] */
  tau = calloc((size_t)nv, sizeof *tau);
  cost = calloc(CYCLES, sizeof *cost);
  if (buf == NULL || q == NULL || P == NULL || J == NULL || tau == NULL || cost == NULL) return fail("malloc", 0);
  if ((st = drm_data_init(&wk, m, buf, ndata)) != DRM_OK) return fail("drm_data_init", st);

  /* the target: 5 cm above the head at the initial posture q = 0, "above" against gravity */
  gnorm = sqrt(m->gravity[0] * m->gravity[0] + m->gravity[1] * m->gravity[1] + m->gravity[2] * m->gravity[2]);
  for (i = 0; i < 3; ++i) up[i] = gnorm > 0.0 ? -m->gravity[i] / gnorm : (i == 2);
  in[0] = q;
  out[0] = P;
  if ((st = drm_kernel_eval(m, &wk, kP, in, out)) != DRM_OK) return fail("point positions", st);
  for (i = 0; i < 3; ++i) pd[i] = P[i + 3 * (size_t)head] + 0.05 * up[i];
  printf("visual_lifting: model %s (nv = %d), head point %d at (%.4f, %.4f, %.4f) m, p_d = (%.4f, %.4f, %.4f) m\n",
         m->name, nv, head, P[3 * head], P[3 * head + 1], P[3 * head + 2], pd[0], pd[1], pd[2]);

  total = now_ns();
  for (c = 0; c < CYCLES; ++c) {
    double t = c * dt, dp[3];
    /* the posture this cycle: a slow sway of every joint from q = 0 (0.1 rad, 0.3 Hz and up) */
    for (j = 0; j < nv; ++j) q[j] = 0.1 * sin(2.0 * 3.14159265358979 * (0.3 + 0.05 * j) * t);
    t0 = now_ns();
    in[0] = q;
    out[0] = P;
    if ((st = drm_kernel_eval(m, &wk, kP, in, out)) != DRM_OK) return fail("point positions", st);
    out[0] = J;
    if ((st = drm_kernel_eval(m, &wk, kJ, in, out)) != DRM_OK) return fail("head Jacobian", st);
    for (i = 0; i < 3; ++i) dp[i] = Kp[i] * (pd[i] - P[i + 3 * (size_t)head]);
    /* tau_h = J_h^T K_p dp with J_h = rows 0..2 of column-major J */
    for (j = 0; j < nv; ++j) tau[j] = J[6 * (size_t)j] * dp[0] + J[1 + 6 * (size_t)j] * dp[1] + J[2 + 6 * (size_t)j] * dp[2];
    cost[c] = now_ns() - t0;
    for (j = 0; j < nv; ++j) {
      if (!isfinite(tau[j])) return fail("tau_h is not finite", 0);
      if (fabs(tau[j]) > tau_norm_max) tau_norm_max = fabs(tau[j]);
    }
    if (c == 0 || c == CYCLES - 1) {
      printf("t = %6.3f s  |p_d - p_h| = %.4f m  tau_h =", t,
             sqrt((pd[0] - P[3 * head]) * (pd[0] - P[3 * head]) + (pd[1] - P[3 * head + 1]) * (pd[1] - P[3 * head + 1]) +
                  (pd[2] - P[3 * head + 2]) * (pd[2] - P[3 * head + 2])));
      for (j = 0; j < nv; ++j) printf(" %.3f", tau[j]);
      printf(" N m\n");
    }
  }
  total = now_ns() - total;
  qsort(cost, CYCLES, sizeof *cost, cmp_ll);
  printf("cycles: %d at %d Hz (%d s simulated) in %.3f ms wall; max |tau_h| = %.3f N m\n", CYCLES, RATE_HZ, SECONDS,
         total / 1e6, tau_norm_max);
  printf("cost per cycle: median %lld ns, p99 %lld ns, max %lld ns (budget at %d Hz: %d ns)\n", cost[CYCLES / 2],
         cost[(CYCLES * 99) / 100], cost[CYCLES - 1], RATE_HZ, 1000000000 / RATE_HZ);
  free(buf), free(q), free(P), free(J), free(tau), free(cost);
  return 0;
}
