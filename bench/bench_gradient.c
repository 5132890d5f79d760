/* bench_gradient.c: the exact gradient of a point's DRMM (drm_measure_gradient, REVERSE: one
 * adjoint kernel call; FORWARD: nv directional-derivative calls) against central differences
 * (CENTRAL: 2 nv measures, each a kernel call, drm_drme_matrix and drm_ellipsoid_analyze), timed
 * interleaved in one run, best of `rounds` rounds of at least `ms` milliseconds each.
 *
 *   bench_gradient POINT_J POINT_N [ROWS [ROUNDS [MS]]]     (ROWS e.g. xyz; default 9 rounds, 20 ms)
 *
 * The model is the one compiled in: -DBENCH_HEADER='"<m>_model.h"' -DBENCH_TABLE=drm_model_<m>
 * (bench/bench.mk). The posture: each joint at a seeded point of the middle 60% of its limits
 * ([-0.3, 0.3] rad for an unlimited one). */
#define _POSIX_C_SOURCE 199309L
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "gradient.h"
#include "map.h"
#include "measures.h"
#include BENCH_HEADER

static double now(void) {
  struct timespec ts;
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static int row_of(char c) { return c == 'x' ? 0 : c == 'y' ? 1 : c == 'z' ? 2 : -1; }

int main(int argc, char **argv) {
  const drm_model *m = &BENCH_TABLE;
  const char *rows = argc > 3 ? argv[3] : "xyz";
  int rounds = argc > 4 ? atoi(argv[4]) : 9, r, i, meth, st;
  double ms = argc > 5 ? atof(argv[5]) : 20.0, best[4] = {1e30, 1e30, 1e30, 1e30}, *q, *g[4], *work, err = 0.0, gmax = 0.0;
  drm_map_spec spec;
  drm_data wk;
  size_t ndata, nwork;
  double *buf;
  unsigned long seed = 12345u;
  static const char *const names[4] = {"", "reverse (adjoint kernel)", "forward (nv directional)", "central differences"};
  if (argc < 3) {
    fprintf(stderr, "usage: %s POINT_J POINT_N [ROWS [ROUNDS [MS]]]\n", argv[0]);
    return 2;
  }
  memset(&spec, 0, sizeof spec);
  spec.point_j = drm_find_point(m, argv[1]);
  spec.point_n = drm_find_point(m, argv[2]);
  spec.m = spec.k = (int)strlen(rows);
  if (spec.point_j < 0 || spec.point_n < 0 || spec.m < 1 || spec.m > 3) {
    fprintf(stderr, "bench_gradient: unknown point or rows\n");
    return 2;
  }
  for (i = 0; i < spec.m; ++i) spec.rows_j[i] = spec.rows_n[i] = row_of(rows[i]);
  spec.rtol = 1e-9;
  ndata = drm_data_work_size(m);
  buf = malloc(ndata * sizeof(double));
  nwork = drm_gradient_work_size(m, &spec);
  work = malloc(nwork * sizeof(double));
  q = malloc((size_t)m->nv * sizeof(double));
  for (meth = 0; meth < 4; ++meth) g[meth] = malloc((size_t)m->nv * sizeof(double));
  if (buf == NULL || work == NULL || q == NULL || drm_data_init(&wk, m, buf, ndata) != DRM_OK) return 1;
  for (i = 0; i < m->nv; ++i) {
    double lo = isfinite(m->lower[i]) ? m->lower[i] : -0.5, hi = isfinite(m->upper[i]) ? m->upper[i] : 0.5, u;
    seed = seed * 6364136223846793005ul + 1442695040888963407ul;
    u = (double)((seed >> 11) & 0xfffffu) / (double)0xfffffu;
    q[i] = 0.5 * (lo + hi) + 0.6 * (u - 0.5) * (hi - lo);
  }
  for (r = 0; r < rounds; ++r)
    for (meth = 1; meth <= 3; ++meth) {
      long n = 0;
      double t0 = now(), t;
      do {
        st = drm_measure_gradient(m, &wk, &spec, DRM_MEASURE_DRMM, meth, q, g[meth], NULL, NULL, work, nwork);
        if (st != DRM_OK) {
          fprintf(stderr, "bench_gradient: %s: %s\n", names[meth], drm_status_message(st));
          return 1;
        }
        ++n;
        t = now() - t0;
      } while (t < 1e-3 * ms);
      if (t / (double)n < best[meth]) best[meth] = t / (double)n;
    }
  for (i = 0; i < m->nv; ++i) {
    err = fmax(err, fabs(g[1][i] - g[3][i]));
    gmax = fmax(gmax, fabs(g[3][i]));
  }
  printf("%s (nv %d, %d points): grad of %s's DRMM (rows %s) under %s's task, best of %d rounds of %.0f ms\n",
         m->name, m->nv, m->npoints, argv[1], rows, argv[2], rounds, ms);
  for (meth = 1; meth <= 3; ++meth) printf("  %-26s %10.2f us\n", names[meth], 1e6 * best[meth]);
  printf("  central / reverse = %.1fx, central / forward = %.1fx; |reverse - central| / |central| = %.1e\n",
         best[3] / best[1], best[3] / best[2], err / gmax);
  free(buf);
  free(work);
  free(q);
  for (meth = 0; meth < 4; ++meth) free(g[meth]);
  return 0;
}
