/* bench_kernels.c: nanoseconds per call of every generated kernel of a model, and of the runtime's
 * measure functions at the model's sizes.
 *
 *   bench_kernels MODEL [--reps N] [--ms T] [--rows ROWS] [--point-j NAME] [--point-n NAME]
 *   bench_kernels --list
 *
 * Each figure is the median over N repetitions (default 7) of a loop timed with
 * clock_gettime(CLOCK_MONOTONIC); the loop's length is calibrated so that one repetition takes about
 * T ms (default 10). Inputs cycle through NQ precomputed configurations (q, q') so that nothing can
 * be hoisted out of the loop, and every loop folds one output into a sink.
 *
 * Kernels are timed twice: through drm_kernel_eval (the runtime's checked call: work sizes, input
 * finiteness) and "direct", the CasADi function itself through the model table's pointer, e.g.
 * manipulator_mass_matrix(arg, res, iw, w, 0).
 *
 * The models compiled in come from DRM_BENCH_MODELS, a list of X(name) entries, one per generated
 * model linked in (the C files under generated/<name>/), e.g. -DDRM_BENCH_MODELS='X(manipulator) X(humanoid)';
 * bench/bench.mk fills it from BENCH_MODELS (by default the models it times). */
#define _POSIX_C_SOURCE 199309L

#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "drm_model.h"
#include "linalg.h"
#include "map.h"
#include "measures.h"

#ifndef DRM_BENCH_MODELS
#define DRM_BENCH_MODELS X(manipulator)
#endif

/* each model's table accessor, as declared in generated/<name>/<name>_model.h */
#define X(name) const drm_model *drm_model_##name##_get(void);
DRM_BENCH_MODELS
#undef X

typedef struct bench_model_entry {
  const char *name;
  const drm_model *(*get)(void);
} bench_model_entry;

static const bench_model_entry bench_models[] = {
#define X(name) {#name, drm_model_##name##_get},
    DRM_BENCH_MODELS
#undef X
};
#define N_BENCH_MODELS (sizeof bench_models / sizeof bench_models[0])

#define NQ 16 /* configurations cycled through */

/* ---- timing -------------------------------------------------------------------------------- */

static double now_ns(void) {
  struct timespec ts;
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return (double)ts.tv_sec * 1e9 + (double)ts.tv_nsec;
}

static volatile double bench_sink; /* every loop stores a value derived from its outputs here */

struct ctx;
/* run the benchmarked call n times (inputs cycling with the loop index); nonzero status on error */
typedef int (*bench_loop)(struct ctx *c, long n);

static int cmp_double(const void *a, const void *b) {
  double x = *(const double *)a, y = *(const double *)b;
  return (x > y) - (x < y);
}

typedef struct timing {
  double median_ns, min_ns; /* per call */
  int status;
} timing;

/* per-call time of fn: calibrate a loop of about target_ns, then the median over reps of it */
static timing time_loop(bench_loop fn, struct ctx *c, int reps, double target_ns, double calls_per_iter) {
  timing t = {0.0, 0.0, DRM_OK};
  double *per = (double *)malloc(sizeof(double) * (size_t)reps);
  long n = 1;
  double el = 0.0;
  int r;
  if (per == NULL) {
    t.status = DRM_ERR_NULL;
    return t;
  }
  for (;;) { /* warm up and calibrate: grow n until the loop takes ~1 ms or a tenth of the target */
    double t0 = now_ns();
    if ((t.status = fn(c, n)) != DRM_OK) {
      free(per);
      return t;
    }
    el = now_ns() - t0;
    if (el > 1e6 || el > 0.1 * target_ns || n > (1L << 40)) break;
    n *= 2;
  }
  n = (long)((double)n * target_ns / (el > 1.0 ? el : 1.0));
  if (n < 1) n = 1;
  for (r = 0; r < reps; ++r) {
    double t0 = now_ns();
    if ((t.status = fn(c, n)) != DRM_OK) break;
    per[r] = (now_ns() - t0) / ((double)n * calls_per_iter);
  }
  if (t.status == DRM_OK) {
    qsort(per, (size_t)reps, sizeof(double), cmp_double);
    t.median_ns = reps % 2 ? per[reps / 2] : 0.5 * (per[reps / 2 - 1] + per[reps / 2]);
    t.min_ns = per[0];
  }
  free(per);
  return t;
}

/* ---- the context --------------------------------------------------------------------------- */

struct ctx {
  const drm_model *model;
  drm_data wk;
  int k; /* kernel index for the kernel loops */
  int n, m, kk, p; /* nv, measured rows, hand rows, min(m, n) */
  int point_j, point_n, rows_j[6], rows_n[6];
  double rtol;
  double *qs, *qds;        /* NQ x nv each */
  double *wM, *wJ;         /* MASS_JACOBIANS_ADJ's weight inputs: nv nv and 6 npoints nv */
  double *out[8];          /* kernel outputs, each of out_len */
  size_t out_len;
  double *M, *Jj, *Jn, *A; /* NQ copies each: n*n, m*n, k*n, m*n */
  double *jdj, *jdn, *rnd; /* NQ x m, NQ x k, NQ x k */
  double *res;             /* outputs of the measure functions, large enough for any */
  double *s, *U, *V;       /* singular values and factors */
  double *work;
  size_t nwork;
  drm_map_spec spec;
  double *map_out; /* 2 * NQ (drmm, rmm) */
};

/* a small deterministic generator: uniform in [lo, hi) */
static double uniform(unsigned long *state, double lo, double hi) {
  *state = *state * 6364136223846793005UL + 1442695040888963407UL;
  return lo + (hi - lo) * (double)((*state >> 11) & ((1UL << 53) - 1)) / 9007199254740992.0;
}

/* ---- the loops ----------------------------------------------------------------------------- */

static int loop_kernel_eval(struct ctx *c, long n) {
  long i;
  double acc = 0.0;
  const drm_kernel *kr = &c->model->kernels[c->k];
  for (i = 0; i < n; ++i) {
    int j = (int)(i % NQ), st;
    const double *in[3];
    in[0] = c->qs + (size_t)j * c->n;
    /* every input is (nv) but the adjoint kernel's weights (drm_model.h's table) */
    in[1] = kr->kind == DRM_KERNEL_MASS_JACOBIANS_ADJ ? c->wM : c->qds + (size_t)j * c->n;
    in[2] = c->wJ;
    st = drm_kernel_eval(c->model, &c->wk, c->k, in, c->out);
    if (st != DRM_OK) return st;
    acc += c->out[kr->n_out - 1][j % 2];
  }
  bench_sink = acc;
  return DRM_OK;
}

static int loop_kernel_direct(struct ctx *c, long n) {
  long i;
  double acc = 0.0;
  const drm_kernel *kr = &c->model->kernels[c->k];
  drm_int a = 0, r = 0, iw = 0, w = 0;
  int t;
  if (kr->work(&a, &r, &iw, &w) != 0 || (size_t)a > c->wk.sz_arg || (size_t)r > c->wk.sz_res) return DRM_ERR_KERNEL;
  for (t = 0; t < (int)a; ++t) c->wk.arg[t] = NULL;
  for (t = 0; t < (int)r; ++t) c->wk.res[t] = t < kr->n_out ? c->out[t] : NULL;
  for (i = 0; i < n; ++i) {
    int j = (int)(i % NQ);
    c->wk.arg[0] = c->qs + (size_t)j * c->n;
    if (kr->n_in > 1) c->wk.arg[1] = kr->kind == DRM_KERNEL_MASS_JACOBIANS_ADJ ? c->wM : c->qds + (size_t)j * c->n;
    if (kr->n_in > 2) c->wk.arg[2] = c->wJ;
    if (kr->eval(c->wk.arg, c->wk.res, c->wk.iw, c->wk.w, 0) != 0) return DRM_ERR_KERNEL;
    acc += c->out[kr->n_out - 1][j % 2];
  }
  bench_sink = acc;
  return DRM_OK;
}

#define NN(c) ((size_t)(c)->n * (size_t)(c)->n)
#define MN(c) ((size_t)(c)->m * (size_t)(c)->n)
#define KN(c) ((size_t)(c)->kk * (size_t)(c)->n)

static int loop_cholesky(struct ctx *c, long n) {
  long i;
  double acc = 0.0;
  for (i = 0; i < n; ++i) {
    int j = (int)(i % NQ), st = drm_cholesky(c->n, c->M + j * NN(c), c->res);
    if (st != DRM_OK) return st;
    acc += c->res[0];
  }
  bench_sink = acc;
  return DRM_OK;
}

static int loop_svd_a(struct ctx *c, long n) {
  long i;
  double acc = 0.0;
  for (i = 0; i < n; ++i) {
    int j = (int)(i % NQ), st = drm_svd(c->m, c->n, c->A + j * MN(c), c->U, c->s, c->V, c->work, c->nwork);
    if (st != DRM_OK) return st;
    acc += c->s[0];
  }
  bench_sink = acc;
  return DRM_OK;
}

static int loop_svd_m(struct ctx *c, long n) {
  long i;
  double acc = 0.0;
  for (i = 0; i < n; ++i) {
    int j = (int)(i % NQ), st = drm_svd(c->n, c->n, c->M + j * NN(c), c->U, c->s, c->V, c->work, c->nwork);
    if (st != DRM_OK) return st;
    acc += c->s[0];
  }
  bench_sink = acc;
  return DRM_OK;
}

static int loop_pinv(struct ctx *c, long n) {
  long i;
  double acc = 0.0;
  for (i = 0; i < n; ++i) {
    int j = (int)(i % NQ), rank = 0;
    int st = drm_pinv(c->kk, c->n, c->Jn + j * KN(c), c->rtol, c->res, &rank, c->work, c->nwork);
    if (st != DRM_OK) return st;
    acc += c->res[0] + rank;
  }
  bench_sink = acc;
  return DRM_OK;
}

static int loop_projector(struct ctx *c, long n) {
  long i;
  double acc = 0.0;
  for (i = 0; i < n; ++i) {
    int j = (int)(i % NQ), rank = 0;
    int st = drm_nullspace_projector(c->kk, c->n, c->Jn + j * KN(c), c->rtol, c->res, &rank, c->work, c->nwork);
    if (st != DRM_OK) return st;
    acc += c->res[0] + rank;
  }
  bench_sink = acc;
  return DRM_OK;
}

static int loop_dme(struct ctx *c, long n) {
  long i;
  double acc = 0.0;
  for (i = 0; i < n; ++i) {
    int j = (int)(i % NQ);
    int st = drm_dme_matrix(c->n, c->m, c->M + j * NN(c), c->Jj + j * MN(c), c->res, c->work, c->nwork);
    if (st != DRM_OK) return st;
    acc += c->res[0];
  }
  bench_sink = acc;
  return DRM_OK;
}

static int loop_rme(struct ctx *c, long n) {
  long i;
  double acc = 0.0;
  for (i = 0; i < n; ++i) {
    int j = (int)(i % NQ), rank = 0;
    int st = drm_rme_matrix(c->n, c->m, c->kk, c->Jj + j * MN(c), c->Jn + j * KN(c), c->rtol, c->res, &rank,
                            c->work, c->nwork);
    if (st != DRM_OK) return st;
    acc += c->res[0];
  }
  bench_sink = acc;
  return DRM_OK;
}

static int loop_drm(struct ctx *c, long n) {
  long i;
  double acc = 0.0;
  for (i = 0; i < n; ++i) {
    int j = (int)(i % NQ), rank = 0;
    int st = drm_drme_matrix(c->n, c->m, c->kk, c->M + j * NN(c), c->Jj + j * MN(c), c->Jn + j * KN(c), NULL, NULL,
                            NULL, c->rtol, c->res, NULL, &rank, c->work, c->nwork);
    if (st != DRM_OK) return st;
    acc += c->res[0];
  }
  bench_sink = acc;
  return DRM_OK;
}

static int loop_drm_offset(struct ctx *c, long n) {
  long i;
  double acc = 0.0, offset[6];
  for (i = 0; i < n; ++i) {
    int j = (int)(i % NQ), rank = 0;
    int st = drm_drme_matrix(c->n, c->m, c->kk, c->M + j * NN(c), c->Jj + j * MN(c), c->Jn + j * KN(c),
                            c->jdj + (size_t)j * c->m, c->jdn + (size_t)j * c->kk, c->rnd + (size_t)j * c->kk,
                            c->rtol, c->res, offset, &rank, c->work, c->nwork);
    if (st != DRM_OK) return st;
    acc += c->res[0] + offset[0];
  }
  bench_sink = acc;
  return DRM_OK;
}

static int loop_analyze(struct ctx *c, long n) {
  long i;
  double acc = 0.0;
  for (i = 0; i < n; ++i) {
    int j = (int)(i % NQ);
    drm_ellipsoid e;
    int st = drm_ellipsoid_analyze(c->m, c->n, c->A + j * MN(c), c->rtol, c->s, c->U, &e, c->work, c->nwork);
    if (st != DRM_OK) return st;
    acc += e.measure;
  }
  bench_sink = acc;
  return DRM_OK;
}

/* one call maps all NQ configurations; reported per configuration */
static int loop_map(struct ctx *c, long n) {
  long i;
  double acc = 0.0;
  for (i = 0; i < n; ++i) {
    int failed = -1;
    int st = drm_reconfiguration_map(c->model, &c->wk, &c->spec, NQ, c->qs, c->map_out, c->map_out + NQ, NULL,
                                     NULL, NULL, NULL, &failed, c->work, c->nwork);
    if (st != DRM_OK) return st;
    acc += c->map_out[i % NQ];
  }
  bench_sink = acc;
  return DRM_OK;
}

/* ---- setup and main ------------------------------------------------------------------------ */

static int parse_rows(const char *s, int *rows) {
  int m = 0;
  if (strcmp(s, "all") == 0) s = "xyzabc";
  for (; *s != '\0'; ++s) {
    const char *names = "xyzabc"; /* a b c: the angular rows wx wy wz */
    const char *hit = strchr(names, *s);
    if (hit == NULL || m >= 6) return -1;
    rows[m++] = (int)(hit - names);
  }
  return m;
}

static int point_or(const drm_model *mdl, const char *name, const char *fallback, int fallback_index) {
  int p;
  if (name != NULL) return drm_find_point(mdl, name);
  p = drm_find_point(mdl, fallback);
  return p >= 0 ? p : fallback_index;
}

static void usage(FILE *f) {
  size_t i;
  fprintf(f,
          "usage: bench_kernels MODEL [--reps N] [--ms T] [--rows ROWS] [--point-j NAME] [--point-n NAME]\n"
          "       bench_kernels --list\n"
          "  ROWS: task rows of both points, letters of x y z (linear) a b c (angular) or 'all' (default xy)\n"
          "  --point-j / --point-n: measured and hand points (default tip2 / tip4, else the first / last point)\n"
          "models compiled in:");
  for (i = 0; i < N_BENCH_MODELS; ++i) fprintf(f, " %s", bench_models[i].name);
  fprintf(f, "\n");
}

static void *xcalloc(size_t count) {
  void *p = calloc(count ? count : 1, sizeof(double));
  if (p == NULL) {
    fprintf(stderr, "bench_kernels: out of memory\n");
    exit(1);
  }
  return p;
}

static void report(const char *label, timing t) {
  if (t.status != DRM_OK)
    printf("  %-44s  failed: %s\n", label, drm_status_message(t.status));
  else
    printf("  %-44s %10.1f %10.1f\n", label, t.median_ns, t.min_ns);
}

int main(int argc, char **argv) {
  const char *model_name = NULL, *pj_name = NULL, *pn_name = NULL, *rows = "xy";
  int reps = 7, i, j, kk;
  double target_ms = 10.0;
  const drm_model *mdl = NULL;
  struct ctx c;
  size_t ndata, maxdim;
  double *wbuf;
  unsigned long rng = 12345UL;
  char label[160];

  for (i = 1; i < argc; ++i) {
    if (strcmp(argv[i], "--list") == 0) {
      size_t t;
      for (t = 0; t < N_BENCH_MODELS; ++t) printf("%s\n", bench_models[t].name);
      return 0;
    } else if (strcmp(argv[i], "-h") == 0 || strcmp(argv[i], "--help") == 0) {
      usage(stdout);
      return 0;
    } else if (strcmp(argv[i], "--reps") == 0 && i + 1 < argc) {
      reps = atoi(argv[++i]);
    } else if (strcmp(argv[i], "--ms") == 0 && i + 1 < argc) {
      target_ms = atof(argv[++i]);
    } else if (strcmp(argv[i], "--rows") == 0 && i + 1 < argc) {
      rows = argv[++i];
    } else if (strcmp(argv[i], "--point-j") == 0 && i + 1 < argc) {
      pj_name = argv[++i];
    } else if (strcmp(argv[i], "--point-n") == 0 && i + 1 < argc) {
      pn_name = argv[++i];
    } else if (argv[i][0] != '-' && model_name == NULL) {
      model_name = argv[i];
    } else {
      usage(stderr);
      return 2;
    }
  }
  if (model_name == NULL || reps < 1 || !(target_ms > 0.0)) {
    usage(stderr);
    return 2;
  }
  for (i = 0; i < (int)N_BENCH_MODELS; ++i)
    if (strcmp(bench_models[i].name, model_name) == 0) mdl = bench_models[i].get();
  if (mdl == NULL) {
    fprintf(stderr, "bench_kernels: model '%s' is not compiled in\n", model_name);
    usage(stderr);
    return 2;
  }

  memset(&c, 0, sizeof c);
  c.model = mdl;
  c.n = mdl->nv;
  c.rtol = 1e-9;
  c.m = parse_rows(rows, c.rows_j);
  if (c.m < 1) {
    fprintf(stderr, "bench_kernels: bad --rows '%s'\n", rows);
    return 2;
  }
  c.kk = parse_rows(rows, c.rows_n);
  c.p = c.m < c.n ? c.m : c.n;
  c.point_j = point_or(mdl, pj_name, "tip2", 0);
  c.point_n = point_or(mdl, pn_name, "tip4", mdl->npoints - 1);
  if (c.point_j < 0 || c.point_n < 0) {
    fprintf(stderr, "bench_kernels: no such point (model points:");
    for (i = 0; i < mdl->npoints; ++i) fprintf(stderr, " %s", mdl->point_names[i]);
    fprintf(stderr, ")\n");
    return 2;
  }

  ndata = drm_data_work_size(mdl);
  wbuf = malloc((ndata ? ndata : 1) * sizeof(double));
  if (ndata == 0 || wbuf == NULL || drm_data_init(&c.wk, mdl, wbuf, ndata) != DRM_OK) {
    fprintf(stderr, "bench_kernels: cannot set up the model's workspace\n");
    return 1;
  }

  /* configurations, and buffers large enough for any kernel's outputs (drm_model.h's table) */
  c.qs = (double *)xcalloc((size_t)NQ * c.n);
  c.qds = (double *)xcalloc((size_t)NQ * c.n);
  for (i = 0; i < NQ * c.n; ++i) {
    c.qs[i] = uniform(&rng, -1.5, 1.5);
    c.qds[i] = uniform(&rng, -1.0, 1.0);
  }
  c.out_len = 6 * (size_t)(mdl->npoints > 0 ? mdl->npoints : 1) * c.n + 12 * (size_t)c.n + NN(&c) + 64;
  for (i = 0; i < 8; ++i) c.out[i] = (double *)xcalloc(c.out_len);
  c.wM = (double *)xcalloc(NN(&c));
  c.wJ = (double *)xcalloc(6 * (size_t)(mdl->npoints > 0 ? mdl->npoints : 1) * c.n);
  {
    unsigned long ws = 7UL;
    size_t t;
    for (t = 0; t < NN(&c); ++t) c.wM[t] = uniform(&ws, -1.0, 1.0);
    for (t = 0; t < 6 * (size_t)(mdl->npoints > 0 ? mdl->npoints : 1) * c.n; ++t) c.wJ[t] = uniform(&ws, -1.0, 1.0);
  }

  /* the measures' inputs at every configuration, from the model's own kernels */
  c.M = (double *)xcalloc((size_t)NQ * NN(&c));
  c.Jj = (double *)xcalloc((size_t)NQ * MN(&c));
  c.Jn = (double *)xcalloc((size_t)NQ * KN(&c));
  c.A = (double *)xcalloc((size_t)NQ * MN(&c));
  c.jdj = (double *)xcalloc((size_t)NQ * c.m);
  c.jdn = (double *)xcalloc((size_t)NQ * c.kk);
  c.rnd = (double *)xcalloc((size_t)NQ * c.kk);
  maxdim = (size_t)(c.n > c.m ? c.n : c.m);
  c.res = (double *)xcalloc(maxdim * maxdim + 64);
  c.s = (double *)xcalloc(maxdim);
  c.U = (double *)xcalloc(maxdim * maxdim);
  c.V = (double *)xcalloc(maxdim * maxdim);
  c.spec.point_j = c.point_j;
  c.spec.point_n = c.point_n;
  c.spec.m = c.m;
  c.spec.k = c.kk;
  memcpy(c.spec.rows_j, c.rows_j, sizeof c.rows_j);
  memcpy(c.spec.rows_n, c.rows_n, sizeof c.rows_n);
  c.spec.rtol = c.rtol;
  c.map_out = (double *)xcalloc(2 * NQ);
  c.nwork = drm_map_work_size(mdl, &c.spec);
  if (drm_svd_work_size(c.n, c.n) > c.nwork) c.nwork = drm_svd_work_size(c.n, c.n);
  if (drm_pinv_work_size(c.kk, c.n) > c.nwork) c.nwork = drm_pinv_work_size(c.kk, c.n);
  if (drm_dme_work_size(c.n, c.m) > c.nwork) c.nwork = drm_dme_work_size(c.n, c.m);
  c.work = (double *)xcalloc(c.nwork);
  {
    int kM = drm_find_kernel(mdl, DRM_KERNEL_MASS_MATRIX, -1);
    int kJj = drm_find_kernel(mdl, DRM_KERNEL_JACOBIAN, c.point_j);
    int kJn = drm_find_kernel(mdl, DRM_KERNEL_JACOBIAN, c.point_n);
    int kAj = drm_find_kernel(mdl, DRM_KERNEL_JACOBIAN_DOT_QDOT, c.point_j);
    int kAn = drm_find_kernel(mdl, DRM_KERNEL_JACOBIAN_DOT_QDOT, c.point_n);
    double *F = (double *)xcalloc(6 * (size_t)c.n); /* a point's full 6-row Jacobian */
    if (kM < 0 || kJj < 0 || kJn < 0 || kAj < 0 || kAn < 0) {
      fprintf(stderr, "bench_kernels: the model lacks M, J or J'q' kernels of the chosen points\n");
      return 1;
    }
    for (j = 0; j < NQ; ++j) {
      const double *in[2];
      double *out[1], a6[6];
      int st = DRM_OK, r;
      in[0] = c.qs + (size_t)j * c.n;
      in[1] = c.qds + (size_t)j * c.n;
      out[0] = c.M + j * NN(&c);
      st |= drm_kernel_eval(mdl, &c.wk, kM, in, out);
      out[0] = F;
      st |= drm_kernel_eval(mdl, &c.wk, kJj, in, out);
      for (kk = 0; kk < c.n; ++kk)
        for (r = 0; r < c.m; ++r) c.Jj[j * MN(&c) + r + (size_t)kk * c.m] = F[c.rows_j[r] + 6 * kk];
      st |= drm_kernel_eval(mdl, &c.wk, kJn, in, out);
      for (kk = 0; kk < c.n; ++kk)
        for (r = 0; r < c.kk; ++r) c.Jn[j * KN(&c) + r + (size_t)kk * c.kk] = F[c.rows_n[r] + 6 * kk];
      out[0] = a6;
      st |= drm_kernel_eval(mdl, &c.wk, kAj, in, out);
      for (r = 0; r < c.m; ++r) c.jdj[j * c.m + r] = a6[c.rows_j[r]];
      st |= drm_kernel_eval(mdl, &c.wk, kAn, in, out);
      for (r = 0; r < c.kk; ++r) {
        c.jdn[j * c.kk + r] = a6[c.rows_n[r]];
        c.rnd[j * c.kk + r] = uniform(&rng, -1.0, 1.0);
      }
      if (st != DRM_OK) {
        fprintf(stderr, "bench_kernels: a kernel failed while preparing inputs\n");
        return 1;
      }
      st = drm_drme_matrix(c.n, c.m, c.kk, c.M + j * NN(&c), c.Jj + j * MN(&c), c.Jn + j * KN(&c), NULL, NULL, NULL,
                          c.rtol, c.A + j * MN(&c), NULL, NULL, c.work, c.nwork);
      if (st != DRM_OK) {
        fprintf(stderr, "bench_kernels: drm_drme_matrix failed while preparing inputs: %s\n", drm_status_message(st));
        return 1;
      }
    }
    free(F);
  }

  printf("bench_kernels: model %s (nv %d, %d points, %d kernels); ns per call, median and min of %d reps of "
         "~%g ms loops; inputs cycle over %d configurations\n",
         mdl->name, c.n, mdl->npoints, mdl->nkernels, reps, target_ms, NQ);
  printf("\n  %-44s %21s %21s\n", "kernel", "drm_kernel_eval", "direct (CasADi fn)");
  printf("  %-44s %10s %10s %10s %10s\n", "", "median", "min", "median", "min");
  for (c.k = 0; c.k < mdl->nkernels; ++c.k) {
    timing te = time_loop(loop_kernel_eval, &c, reps, target_ms * 1e6, 1.0);
    timing td = time_loop(loop_kernel_direct, &c, reps, target_ms * 1e6, 1.0);
    if (te.status != DRM_OK || td.status != DRM_OK) {
      printf("  %-44s  failed: %s\n", mdl->kernels[c.k].name,
             drm_status_message(te.status != DRM_OK ? te.status : td.status));
      continue;
    }
    printf("  %-44s %10.1f %10.1f %10.1f %10.1f\n", mdl->kernels[c.k].name, te.median_ns, te.min_ns, td.median_ns,
           td.min_ns);
  }

  printf("\n  runtime (n = %d; measured point %s, %d rows; hand %s, %d rows; rtol %g)\n", c.n,
         mdl->point_names[c.point_j], c.m, mdl->point_names[c.point_n], c.kk, c.rtol);
  printf("  %-44s %10s %10s\n", "function", "median", "min");
  {
    const double T = target_ms * 1e6;
    sprintf(label, "drm_cholesky %dx%d (M)", c.n, c.n);
    report(label, time_loop(loop_cholesky, &c, reps, T, 1.0));
    sprintf(label, "drm_svd %dx%d (A_j)", c.m, c.n);
    report(label, time_loop(loop_svd_a, &c, reps, T, 1.0));
    sprintf(label, "drm_svd %dx%d (M)", c.n, c.n);
    report(label, time_loop(loop_svd_m, &c, reps, T, 1.0));
    sprintf(label, "drm_pinv %dx%d (J_n)", c.kk, c.n);
    report(label, time_loop(loop_pinv, &c, reps, T, 1.0));
    sprintf(label, "drm_nullspace_projector %dx%d (J_n)", c.kk, c.n);
    report(label, time_loop(loop_projector, &c, reps, T, 1.0));
    report("drm_dme_matrix", time_loop(loop_dme, &c, reps, T, 1.0));
    report("drm_rme_matrix", time_loop(loop_rme, &c, reps, T, 1.0));
    report("drm_drme_matrix", time_loop(loop_drm, &c, reps, T, 1.0));
    report("drm_drme_matrix with the offset of eq. (13)", time_loop(loop_drm_offset, &c, reps, T, 1.0));
    sprintf(label, "drm_ellipsoid_analyze %dx%d (A_j)", c.m, c.n);
    report(label, time_loop(loop_analyze, &c, reps, T, 1.0));
    report("drm_reconfiguration_map, per configuration", time_loop(loop_map, &c, reps, T, (double)NQ));
  }
  printf("  (sink %g)\n", bench_sink);
  for (i = 0; i < 8; ++i) free(c.out[i]);
  free(c.qs);
  free(c.qds);
  free(c.wM);
  free(c.wJ);
  free(c.M);
  free(c.Jj);
  free(c.Jn);
  free(c.A);
  free(c.jdj);
  free(c.jdn);
  free(c.rnd);
  free(c.res);
  free(c.s);
  free(c.U);
  free(c.V);
  free(c.map_out);
  free(c.work);
  free(wbuf);
  return 0;
}
