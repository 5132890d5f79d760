/* profile_kernels.c: calls one kernel of one model N times, for bench/profile_kernels.py to run
 * under valgrind's cachegrind (instruction and simulated cache-miss counts do not depend on the
 * load of a shared machine, unlike timings).
 *
 *   profile_kernels K N [direct|checked]
 *
 * K: the kernel's index in the model table, or "all" (every kernel in turn, N calls each, for
 * callgrind's per-function counts); N: calls (N = 0 gives the set-up's counts, which the driver
 * subtracts); direct: CasADi's function through the table's pointer (the default, what
 * bench_kernels calls "direct"), checked: drm_kernel_eval. Inputs: q and qd drawn once in
 * [-1, 1]^nv by a fixed linear congruential generator. The model is the one linked in:
 * -DDRM_PROFILE_MODEL=<name> (its table's getter drm_model_<name>_get). */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "drm_model.h"

#ifndef DRM_PROFILE_MODEL
#error "define DRM_PROFILE_MODEL=<model name>"
#endif
#define GETTER_(n) drm_model_##n##_get
#define GETTER(n) GETTER_(n)
const drm_model *GETTER(DRM_PROFILE_MODEL)(void);

/* a bound on every output of kernel k (drm_model.h's table; the exact counts are the runtime's,
 * internal): M, every point's J, a contact table's J, link poses */
static size_t out_bound(const drm_model *m, const drm_kernel *k) {
  size_t n = (size_t)m->nv, np = (size_t)m->npoints, nc = k->point > 0 ? (size_t)k->point : 0;
  return n * n + 6 * (np + nc) * n + 12 * n + 6;
}

static int run(const drm_model *m, drm_data *wk, int k, long reps, int checked, const double *const *in,
               double *sink) {
  const drm_kernel *kn = &m->kernels[k];
  double *outs[8] = {0};
  int st = 0;
  if (kn->n_out > 8) return 1;
  for (int i = 0; i < kn->n_out && st == 0; i++)
    if (!(outs[i] = calloc(out_bound(m, kn), sizeof(double)))) st = 1;
  for (long r = 0; r < reps && st == 0; r++) {
    if (checked) {
      st = drm_kernel_eval(m, wk, k, in, outs) != DRM_OK;
    } else {
      for (int i = 0; i < kn->n_in; i++) wk->arg[i] = in[i];
      for (int i = 0; i < kn->n_out; i++) wk->res[i] = outs[i];
      st = kn->eval(wk->arg, wk->res, wk->iw, wk->w, 0) != 0;
    }
    if (st == 0) *sink += outs[0][0];
  }
  for (int i = 0; i < kn->n_out; i++) free(outs[i]);
  return st;
}

int main(int argc, char **argv) {
  const drm_model *m = GETTER(DRM_PROFILE_MODEL)();
  if (argc < 3) {
    fprintf(stderr, "usage: %s K|all N [direct|checked]\n", argv[0]);
    return 2;
  }
  int all = strcmp(argv[1], "all") == 0;
  int k = all ? 0 : atoi(argv[1]);
  long reps = atol(argv[2]);
  int checked = argc > 3 && strcmp(argv[3], "checked") == 0;
  if (k < 0 || k >= m->nkernels || reps < 0) {
    fprintf(stderr, "profile_kernels: kernel index 0..%d or all, and N >= 0\n", m->nkernels - 1);
    return 2;
  }
  size_t ndata = drm_data_work_size(m);
  double *buf = malloc(ndata * sizeof(double));
  double *q = malloc(2 * (size_t)m->nv * sizeof *q);
  drm_data wk;
  if (!buf || !q || drm_data_init(&wk, m, buf, ndata) != DRM_OK) return 1;
  unsigned long s = 12345;
  for (int i = 0; i < 2 * m->nv; i++) {
    s = s * 6364136223846793005UL + 1442695040888963407UL;
    q[i] = (double)(s >> 11) / (double)(1UL << 53) * 2.0 - 1.0;
  }
  const double *in[2] = {q, q + m->nv};
  double sink = 0.0;
  int st = 0;
  for (int i = all ? 0 : k; i < (all ? m->nkernels : k + 1) && st == 0; i++)
    st = run(m, &wk, i, reps, checked, in, &sink);
  printf("%s %g\n", all ? "all" : m->kernels[k].name, sink);
  free(q);
  free(buf);
  return st;
}
