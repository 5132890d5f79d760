/* nullspace_drmm_exact.c: nullspace_drmm.c's controller with the exact gradient. The
 * paper's 4-link arm holds the hand (link 4's tip, x y) still while climbing link 2's DRMM (tip2,
 * x y); the gradient comes from drm_measure_gradient (the model's adjoint kernel and the runtime's
 * derivative of the measure through M^-1, the pseudo-inverse and the null-space projector), and
 * the loop is the runtime's drm_climb:
 *   dq = k (I - J4^+ J4) grad DRMM,  |dq| <= 0.01 rad (halved when a step would lower DRMM),
 *   then Gauss-Newton corrections of the hand's drift.
 * nullspace_drmm.c (central differences, h = 1e-6) stays as the oracle: at the start posture this
 * program compares the exact gradient with drm_measure_gradient's CENTRAL method and fails if they
 * differ by more than 1e-6 (relative). Every 25 steps it prints DRMM and the hand's drift; it exits
 * nonzero unless DRMM rose and the drift stayed below 1e-6 m.
 *
 *   cc -std=c99 -O2 nullspace_drmm_exact.c -I$PREFIX/include $PREFIX/lib/libdrmkernels.a -lm */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <drmkernels/climb.h>
#include <drmkernels/gradient.h>
#include <drmkernels/manipulator_model.h>

#define NV 4
#define STEPS 300
#define DRIFT_LIMIT 1e-6

static int fail(const char *what, int st) {
  fprintf(stderr, "nullspace_drmm_exact: %s: %s (status %d)\n", what, drm_status_message(st), st);
  return 1;
}

int main(void) {
  const drm_model *model = &drm_model_manipulator;
  const double deg = 3.14159265358979323846 / 180.0;
  double q0[NV] = {-30.0 * deg, 60.0 * deg, -60.0 * deg, 60.0 * deg}, g[NV], gfd[NV], err = 0.0, gmax = 0.0;
  double *Q, measure[STEPS + 1], drift[STEPS + 1], *work, max_drift = 0.0;
  drm_map_spec spec;
  drm_climb_params p;
  drm_ellipsoid e;
  drm_data wk;
  size_t ndata, nwork, ng;
  double *wbuf;
  int i, st, steps;

  memset(&spec, 0, sizeof spec);
  spec.point_j = drm_find_point(model, "tip2");
  spec.point_n = drm_find_point(model, "tip4");
  if (spec.point_j < 0 || spec.point_n < 0) return fail("points tip2 and tip4", DRM_ERR_NOT_FOUND);
  spec.m = spec.k = 2; /* the x y rows of both */
  spec.rows_j[0] = spec.rows_n[0] = 0;
  spec.rows_j[1] = spec.rows_n[1] = 1;
  spec.rtol = 1e-9;
  memset(&p, 0, sizeof p);
  p.kind = DRM_MEASURE_DRMM;
  p.nheld = 2; /* the hand's x and y */
  p.held_point[0] = p.held_point[1] = spec.point_n;
  p.held_row[0] = 0;
  p.held_row[1] = 1;
  p.gain = 0.05;
  p.max_step = 0.01;
  p.min_step = 1e-7;
  p.limit_margin = 0.0;
  p.iterations = STEPS;

  ndata = drm_data_work_size(model);
  ng = drm_gradient_work_size(model, &spec);
  nwork = drm_climb_work_size(model, &spec, &p);
  if (ng > nwork) nwork = ng;
  wbuf = malloc(ndata * sizeof(double));
  work = malloc(nwork * sizeof(double));
  Q = malloc((size_t)NV * (STEPS + 1) * sizeof(double));
  if (wbuf == NULL || work == NULL || Q == NULL) return fail("malloc", 0);
  if ((st = drm_data_init(&wk, model, wbuf, ndata)) != DRM_OK) return fail("drm_data_init", st);

  /* the exact gradient against the central differences, at the start */
  st = drm_measure_gradient(model, &wk, &spec, DRM_MEASURE_DRMM, DRM_GRADIENT_AUTO, q0, g, NULL, &e, work, nwork);
  if (st != DRM_OK) return fail("drm_measure_gradient", st);
  st = drm_measure_gradient(model, &wk, &spec, DRM_MEASURE_DRMM, DRM_GRADIENT_CENTRAL, q0, gfd, NULL, NULL, work,
                            nwork);
  if (st != DRM_OK) return fail("drm_measure_gradient (central)", st);
  for (i = 0; i < NV; ++i) {
    err = fmax(err, fabs(g[i] - gfd[i]));
    gmax = fmax(gmax, fabs(gfd[i]));
  }
  printf("nullspace_drmm_exact: model %s, hand = tip4 (x y) held, measured link = tip2 (x y)\n", model->name);
  printf("grad DRMM exact   %12.8f %12.8f %12.8f %12.8f\n", g[0], g[1], g[2], g[3]);
  printf("grad DRMM central %12.8f %12.8f %12.8f %12.8f   (relative difference %.1e)\n", gfd[0], gfd[1], gfd[2],
         gfd[3], err / gmax);
  if (!(err <= 1e-6 * gmax)) {
    fprintf(stderr, "nullspace_drmm_exact: the exact gradient and the differences disagree\n");
    return 4;
  }

  if ((st = drm_climb(model, &wk, &spec, &p, q0, Q, measure, drift, &steps, work, nwork)) != DRM_OK)
    return fail("drm_climb", st);
  printf("%5s %12s %12s   q [deg]\n", "step", "DRMM", "drift [m]");
  for (i = 0; i <= steps; ++i) {
    const double *q = Q + (size_t)NV * i;
    if (drift[i] > max_drift) max_drift = drift[i];
    if (i % 25 == 0 || i == steps)
      printf("%5d %12.6f %12.3e   %7.2f %7.2f %7.2f %7.2f\n", i, measure[i], drift[i], q[0] / deg, q[1] / deg,
             q[2] / deg, q[3] / deg);
  }
  printf("DRMM %.6f -> %.6f (%+.1f%%), max hand drift %.3e m over %d steps (limit %.0e m)\n", measure[0],
         measure[steps], 100.0 * (measure[steps] - measure[0]) / measure[0], max_drift, steps, DRIFT_LIMIT);
  free(Q);
  free(work);
  free(wbuf);
  if (!(measure[steps] > measure[0])) {
    fprintf(stderr, "nullspace_drmm_exact: DRMM did not rise\n");
    return 2;
  }
  if (!(max_drift < DRIFT_LIMIT)) {
    fprintf(stderr, "nullspace_drmm_exact: the hand drifted %.3e m >= %.0e m\n", max_drift, DRIFT_LIMIT);
    return 3;
  }
  printf("ok: DRMM rose while the hand stayed within %.0e m\n", DRIFT_LIMIT);
  return 0;
}
