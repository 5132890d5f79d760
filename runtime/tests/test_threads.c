/* test_threads.c: one model evaluated from several threads at once, each with its own drm_data,
 * workspace and outputs, gives results bit-identical to a serial run. The runtime keeps no
 * globals and the tables are read-only, so nothing may differ; run under -fsanitize=thread
 * (make ctest-tsan) it also shows there is no data race.
 *
 * Each job evaluates, at a fixed set of configurations of the paper's arm: every kernel of the
 * table; DRM, RME and DME matrices and their ellipsoids; and one reconfiguration map. */
#include <pthread.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "drm.h"
#include "manipulator_model.h"
#include "manipulator_paper_model.h"

#define NTHREADS 8
#define ROUNDS 3
#define NCONF 64
#define NV 4
#define OUT_PER_CONF 1024 /* doubles of output per configuration: every kernel's, then the measures' */

typedef struct job {
  const drm_model *m;
  const double *Q; /* (NV x NCONF) */
  double *out;     /* (OUT_PER_CONF x NCONF), then the map's drmm, rmm and sv_drm (4 NCONF) */
  int status;
} job;

static size_t out_len(void) { return (size_t)OUT_PER_CONF * NCONF + 4 * (size_t)NCONF; }

/* the documented length of output i of a kernel of this kind */
static size_t out_count(const drm_model *m, int kind, int i) {
  size_t nv = (size_t)m->nv, np = (size_t)m->npoints;
  switch (kind) {
  case DRM_KERNEL_MASS_MATRIX: return nv * nv;
  case DRM_KERNEL_BIAS:
  case DRM_KERNEL_GRAVITY: return nv;
  case DRM_KERNEL_POINT_POSITIONS: return 3 * np;
  case DRM_KERNEL_LINK_POSES: return 12 * nv;
  case DRM_KERNEL_COM:
  case DRM_KERNEL_COM_JACOBIAN_DOT_QDOT: return 3;
  case DRM_KERNEL_COM_JACOBIAN: return 3 * nv;
  case DRM_KERNEL_JACOBIAN: return 6 * nv;
  case DRM_KERNEL_JACOBIAN_DOT_QDOT: return 6;
  case DRM_KERNEL_DYNAMICS: return i == 0 ? nv * nv : (i == 1 || i == 2) ? nv : 6 * np * nv;
  case DRM_KERNEL_MASS_JACOBIANS: return i == 0 ? nv * nv : 6 * np * nv;
  case DRM_KERNEL_MASS_BIAS_GRAVITY: return i == 0 ? nv * nv : nv;
  case DRM_KERNEL_MASS_JACOBIANS_DIR: return i == 0 ? nv * nv : 6 * np * nv;
  case DRM_KERNEL_MASS_JACOBIANS_ADJ: return nv;
  default: return 0;
  }
}

static void *run(void *arg) {
  job *jb = (job *)arg;
  const drm_model *m = jb->m;
  size_t ndata = drm_data_work_size(m), nwork;
  double *buf = malloc(ndata * sizeof(double));
  drm_data wk;
  drm_map_spec spec;
  double *work, qd[NV] = {0.3, -0.2, 0.5, 0.1};
  int c, k, i, j, st = DRM_OK, tip2 = drm_find_point(m, "tip2"), tip4 = drm_find_point(m, "tip4");
  memset(&spec, 0, sizeof spec);
  spec.point_j = tip2, spec.point_n = tip4, spec.m = 2, spec.k = 2;
  spec.rows_j[0] = spec.rows_n[0] = 0, spec.rows_j[1] = spec.rows_n[1] = 1;
  spec.rtol = 1e-9;
  nwork = drm_map_work_size(m, &spec);
  if (drm_drme_work_size(NV, 2, 2) > nwork) nwork = drm_drme_work_size(NV, 2, 2);
  if (drm_rme_work_size(NV, 2, 2) > nwork) nwork = drm_rme_work_size(NV, 2, 2);
  if (drm_dme_work_size(NV, 2) > nwork) nwork = drm_dme_work_size(NV, 2);
  if (drm_ellipsoid_work_size(2, NV) > nwork) nwork = drm_ellipsoid_work_size(2, NV);
  work = malloc(nwork * sizeof(double));
  memset(jb->out, 0, out_len() * sizeof(double));
  if (buf == NULL || work == NULL || tip2 < 0 || tip4 < 0 || m->nv != NV) {
    st = -100;
    goto done;
  }
  if ((st = drm_data_init(&wk, m, buf, ndata)) != DRM_OK) goto done;
  for (c = 0; c < NCONF; ++c) {
    double *o = jb->out + (size_t)c * OUT_PER_CONF, *end = o + OUT_PER_CONF;
    double *M, *J2, *J4, *A, *R, *E, F2[6 * NV], F4[6 * NV], s[2];
    const double *in[3];
    double *outs[4];
    drm_ellipsoid e;
    in[0] = jb->Q + (size_t)c * NV, in[1] = qd;
    /* every kernel of the table, outputs packed one after another; the adjoint kernel's weights
     * (Mbar (NV x NV), Jbar (6 npoints x NV)) are fixed numbers, the directional one's v is qd */
    for (k = 0; k < m->nkernels; ++k) {
      double wts[NV * NV + 6 * 8 * NV];
      if (m->kernels[k].kind == DRM_KERNEL_MASS_JACOBIANS_ADJ) {
        if (m->npoints > 8) {
          st = -102;
          goto done;
        }
        for (i = 0; i < NV * NV + 6 * 8 * NV; ++i) wts[i] = 0.01 * (double)(i % 17) - 0.07;
        in[1] = wts, in[2] = wts + NV * NV;
      } else {
        in[1] = qd;
      }
      for (i = 0; i < m->kernels[k].n_out && i < 4; ++i) {
        outs[i] = o;
        o += out_count(m, m->kernels[k].kind, i);
      }
      if (o + 64 > end) {
        st = -101;
        goto done;
      }
      if ((st = drm_kernel_eval(m, &wk, k, in, outs)) != DRM_OK) goto done;
    }
    /* the measures at this configuration */
    M = o, J2 = M + NV * NV, J4 = J2 + 2 * NV, A = J4 + 2 * NV, R = A + 2 * NV, E = R + 2 * NV;
    outs[0] = M;
    if ((st = drm_kernel_eval(m, &wk, drm_find_kernel(m, DRM_KERNEL_MASS_MATRIX, -1), in, outs)) != DRM_OK) goto done;
    outs[0] = F2;
    if ((st = drm_kernel_eval(m, &wk, drm_find_kernel(m, DRM_KERNEL_JACOBIAN, tip2), in, outs)) != DRM_OK) goto done;
    outs[0] = F4;
    if ((st = drm_kernel_eval(m, &wk, drm_find_kernel(m, DRM_KERNEL_JACOBIAN, tip4), in, outs)) != DRM_OK) goto done;
    for (j = 0; j < NV; ++j) {
      J2[2 * j] = F2[6 * j], J2[2 * j + 1] = F2[6 * j + 1];
      J4[2 * j] = F4[6 * j], J4[2 * j + 1] = F4[6 * j + 1];
    }
    if ((st = drm_drme_matrix(NV, 2, 2, M, J2, J4, NULL, NULL, NULL, 1e-9, A, NULL, NULL, work, nwork)) != DRM_OK)
      goto done;
    if ((st = drm_rme_matrix(NV, 2, 2, J2, J4, 1e-9, R, NULL, work, nwork)) != DRM_OK) goto done;
    if ((st = drm_dme_matrix(NV, 2, M, J2, E, work, nwork)) != DRM_OK) goto done;
    if ((st = drm_ellipsoid_analyze(2, NV, A, 1e-9, s, NULL, &e, work, nwork)) != DRM_OK) goto done;
    o = E + 2 * NV;
    o[0] = e.measure, o[1] = e.volume, o[2] = s[0], o[3] = s[1];
  }
  {
    double *mp = jb->out + (size_t)OUT_PER_CONF * NCONF;
    st = drm_reconfiguration_map(m, &wk, &spec, NCONF, jb->Q, mp, mp + NCONF, NULL, NULL, mp + 2 * NCONF, NULL, NULL,
                                 work, nwork);
  }
done:
  jb->status = st;
  free(buf);
  free(work);
  return NULL;
}

static int check_model(const drm_model *m) {
  double Q[NV * NCONF];
  double *ref = malloc(out_len() * sizeof(double));
  double *outs[NTHREADS];
  job serial, jobs[NTHREADS];
  pthread_t th[NTHREADS];
  uint64_t s = 12345;
  int i, r, bad = 0;
  for (i = 0; i < NV * NCONF; ++i) {
    s = s * 6364136223846793005ULL + 1442695040888963407ULL;
    Q[i] = ((double)(s >> 11) / 9007199254740992.0 * 2.0 - 1.0) * 3.0;
  }
  serial.m = m, serial.Q = Q, serial.out = ref;
  run(&serial);
  if (serial.status != DRM_OK) {
    fprintf(stderr, "test_threads: %s: serial run failed: %s\n", m->name, drm_status_message(serial.status));
    return 1;
  }
  for (i = 0; i < NTHREADS; ++i) outs[i] = malloc(out_len() * sizeof(double));
  for (r = 0; r < ROUNDS; ++r) {
    for (i = 0; i < NTHREADS; ++i) {
      jobs[i].m = m, jobs[i].Q = Q, jobs[i].out = outs[i], jobs[i].status = -99;
      if (pthread_create(&th[i], NULL, run, &jobs[i]) != 0) {
        fprintf(stderr, "test_threads: pthread_create failed\n");
        return 1;
      }
    }
    for (i = 0; i < NTHREADS; ++i) pthread_join(th[i], NULL);
    for (i = 0; i < NTHREADS; ++i) {
      if (jobs[i].status != DRM_OK) {
        fprintf(stderr, "test_threads: %s: thread %d: %s\n", m->name, i, drm_status_message(jobs[i].status));
        bad = 1;
      } else if (memcmp(outs[i], ref, out_len() * sizeof(double)) != 0) {
        fprintf(stderr, "test_threads: %s: thread %d, round %d differs from the serial run\n", m->name, i, r);
        bad = 1;
      }
    }
  }
  for (i = 0; i < NTHREADS; ++i) free(outs[i]);
  free(ref);
  if (!bad)
    printf("test_threads: %s: %d threads x %d rounds, %d configurations each: bit-identical to serial\n", m->name,
           NTHREADS, ROUNDS, NCONF);
  return bad;
}

int main(void) {
  int bad = check_model(&drm_model_manipulator);
  bad |= check_model(&drm_model_manipulator_paper);
  return bad;
}
