/* bench_map.c: the 4-link arm's reconfiguration map alone, one C loop without Python or numpy
 * (bench_manipulator.py times it end to end against numpy): drm_reconfiguration_map over the
 * paper's 179 x 179 grid (q2, q4 in 1..179 deg), DRMM and RMM of tip2 under the hand task on tip4,
 * x-y rows, rtol 1e-9, outputs reused from run to run. Prints the median and the fastest of N
 * runs (default 41) and a checksum of the maps. For profiling: `make bench-map`, then
 * `valgrind --tool=callgrind bench/bin/bench_map 3` counts its instructions per function. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "map.h"
#include "manipulator_model.h"

static double now(void) {
  struct timespec t;
  clock_gettime(CLOCK_MONOTONIC, &t);
  return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}

static int by_value(const void *a, const void *b) {
  double x = *(const double *)a, y = *(const double *)b;
  return x < y ? -1 : x > y;
}

int main(int argc, char **argv) {
  const drm_model *m = drm_model_manipulator_get();
  const double deg = 3.14159265358979323846 / 180.0;
  enum { N = 179, COUNT = N * N };
  int reps = argc > 1 ? atoi(argv[1]) : 41, i, j, failed = -1, st;
  double *Q = malloc(sizeof(double) * 4 * COUNT), *out = malloc(sizeof(double) * 6 * COUNT), *t, *w, sum = 0.0;
  int *ranks = malloc(sizeof(int) * 2 * COUNT);
  size_t nwk = drm_data_work_size(m), nw;
  double *buf = malloc(nwk * sizeof(double));
  drm_data wk;
  drm_map_spec spec;
  if (reps < 1 || reps > 100000) {
    fprintf(stderr, "usage: bench_map [runs, 1..100000]\n");
    return 2;
  }
  t = malloc(sizeof(double) * (size_t)reps);
  if (Q == NULL || out == NULL || ranks == NULL || buf == NULL || t == NULL ||
      drm_data_init(&wk, m, buf, nwk) != DRM_OK) {
    fprintf(stderr, "bench_map: out of memory or no workspace\n");
    return 1;
  }
  for (i = 0; i < N; ++i)
    for (j = 0; j < N; ++j) {
      double q2 = (i + 1) * deg, q4 = (j + 1) * deg, *q = Q + 4 * (i * N + j);
      q[0] = -q2 / 2.0, q[1] = q2, q[2] = -(q2 + q4) / 2.0, q[3] = q4;
    }
  memset(&spec, 0, sizeof spec);
  spec.point_j = drm_find_point(m, "tip2");
  spec.point_n = drm_find_point(m, "tip4");
  spec.m = spec.k = 2;
  spec.rows_j[1] = spec.rows_n[1] = 1;
  spec.rtol = 1e-9;
  nw = drm_map_work_size(m, &spec);
  w = malloc(sizeof(double) * nw);
  if (w == NULL) return 1;
  for (i = 0; i < reps; ++i) {
    double t0 = now();
    st = drm_reconfiguration_map(m, &wk, &spec, COUNT, Q, out, out + COUNT, ranks, ranks + COUNT, out + 2 * COUNT,
                                 out + 4 * COUNT, &failed, w, nw);
    t[i] = now() - t0;
    if (st != DRM_OK) {
      fprintf(stderr, "bench_map: %s at configuration %d\n", drm_status_message(st), failed);
      return 1;
    }
  }
  for (i = 0; i < 6 * COUNT; ++i) sum += out[i];
  qsort(t, (size_t)reps, sizeof(double), by_value);
  printf("bench_map: %d configurations, %d runs: median %.3f ms, fastest %.3f ms (%.1f ns a configuration); "
         "checksum %.17g\n",
         COUNT, reps, t[reps / 2] * 1e3, t[0] * 1e3, t[reps / 2] / COUNT * 1e9, sum);
  free(Q), free(out), free(ranks), free(buf), free(t), free(w);
  return 0;
}
