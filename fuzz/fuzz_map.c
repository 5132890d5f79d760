/* fuzz_map.c: drm_map_work and drm_reconfiguration_map over every generated model, with random
 * specs (points, row counts and rows out of range, bad rtol), configuration counts (0,
 * negative), NaN/Inf/huge configurations, NULL optional and required outputs and short
 * workspaces. Outputs are blocks of exactly the documented size. */
#include "fuzz_common.h"
#include "fuzz_models.h"

static const drm_model *const MODELS[] = {FUZZ_MODELS};
#define NMODELS ((int)(sizeof MODELS / sizeof MODELS[0]))

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);
int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size) {
  fz f;
  const drm_model *m;
  drm_map_spec spec;
  drm_work wk;
  void *wkbuf;
  int i, st, nv, np, count, p, spec_bad = 0, bad_q = 0, short_ws = 0, nulls, failed = -7;
  size_t need, nwork, q_count;
  double *Q, *drmm, *rmm, *sv_drm, *sv_rme, *w;
  int *rank_drm, *rank_rme;
  f.p = data;
  f.n = size;
  m = MODELS[fz_u8(&f) % NMODELS];
  nv = m->nv;
  np = m->npoints;
  memset(&spec, 0, sizeof spec);
  spec.point_j = (int)(fz_u8(&f) % (uint8_t)(np + 3)) - 1;
  spec.point_n = (int)(fz_u8(&f) % (uint8_t)(np + 3)) - 1;
  spec.m = (int)(fz_u8(&f) % 9) - 1;
  spec.k = (int)(fz_u8(&f) % 9) - 1;
  for (i = 0; i < 6; ++i) {
    uint8_t c = fz_u8(&f);
    spec.rows_j[i] = c < 240 ? c % 6 : (int)(c % 4) * 3 - 4; /* -4, -1, 2, 5 */
    c = fz_u8(&f);
    spec.rows_n[i] = c < 240 ? c % 6 : (int)(c % 3) + 5; /* 5, 6, 7 */
  }
  spec.rtol = fz_rtol(&f);
  if (spec.point_j < 0 || spec.point_j >= np || spec.point_n < 0 || spec.point_n >= np) spec_bad = 1;
  if (spec.m < 1 || spec.m > 6 || spec.k < 1 || spec.k > 6) spec_bad = 1;
  for (i = 0; i < spec.m && i < 6; ++i)
    if (spec.rows_j[i] < 0 || spec.rows_j[i] > 5) spec_bad = 1;
  for (i = 0; i < spec.k && i < 6; ++i)
    if (spec.rows_n[i] < 0 || spec.rows_n[i] > 5) spec_bad = 1;
  count = (int)(fz_u8(&f) % 6) - 1;
  if (fz_chance(&f, 4)) count = (int)fz_u32(&f) | (int)0x80000000; /* negative */
  nulls = fz_u8(&f) & 0x1f;
  need = drm_map_work(nulls == 1 ? NULL : m, nulls == 2 ? NULL : &spec);
  if (nulls == 1 || nulls == 2 || spec_bad) {
    if (need != 0) FZ_FAIL("drm_map_work = %zu for a bad spec", need);
  } else if (need == 0) {
    FZ_FAIL("drm_map_work = 0 for a good spec");
  }
  nwork = fz_nwork(&f, need, &short_ws);
  q_count = count > 0 ? (size_t)count : 0;
  Q = fz_doubles(&f, q_count * (size_t)nv, &bad_q);
  if (!bad_q && fz_chance(&f, 200)) /* a tame configuration most of the time */
    for (i = 0; i < (int)(q_count * (size_t)nv); ++i) Q[i] = fmod(Q[i], 3.0);
  p = spec.m >= 1 && spec.m <= 6 ? (spec.m < nv ? spec.m : nv) : 0;
  drmm = fz_out(q_count);
  rmm = fz_out(q_count);
  sv_drm = fz_out(q_count * (size_t)p);
  sv_rme = fz_out(q_count * (size_t)p);
  rank_drm = (int *)malloc(q_count * sizeof(int) + 1);
  rank_rme = (int *)malloc(q_count * sizeof(int) + 1);
  w = fz_out(nwork);
  wkbuf = malloc(drm_work_size(m));
  if (rank_drm == NULL || rank_rme == NULL || wkbuf == NULL) abort();
  if (drm_work_init(&wk, m, wkbuf, drm_work_size(m)) != DRM_OK) FZ_FAIL("drm_work_init");
  {
    uint8_t opt = fz_u8(&f);
    st = drm_reconfiguration_map(nulls == 1 ? NULL : m, nulls == 3 ? NULL : &wk, nulls == 2 ? NULL : &spec, count,
                                 nulls == 4 ? NULL : Q, nulls == 5 ? NULL : drmm, nulls == 6 ? NULL : rmm,
                                 opt & 1 ? NULL : rank_drm, opt & 2 ? NULL : rank_rme, opt & 4 ? NULL : sv_drm,
                                 opt & 8 ? NULL : sv_rme, opt & 16 ? NULL : &failed, nulls == 7 ? NULL : w, nwork);
    fz_expect_error("drm_reconfiguration_map", st,
                    spec_bad || count < 0 || (bad_q && count > 0) || short_ws || (nulls >= 1 && nulls <= 7) ||
                        !(isfinite(spec.rtol) && spec.rtol >= 0.0 && spec.rtol < 1.0),
                    "bad input");
    if (st == DRM_OK) {
      fz_expect_finite("drm_reconfiguration_map", "drmm", q_count, drmm);
      fz_expect_finite("drm_reconfiguration_map", "rmm", q_count, rmm);
      if (!(opt & 4)) fz_expect_finite("drm_reconfiguration_map", "sv_drm", q_count * (size_t)p, sv_drm);
      if (!(opt & 8)) fz_expect_finite("drm_reconfiguration_map", "sv_rme", q_count * (size_t)p, sv_rme);
      if (!(opt & 16) && failed != -1) FZ_FAIL("drm_reconfiguration_map: failed_at = %d on success", failed);
    } else if (!(opt & 16) && (failed < -1 || failed >= (count > 0 ? count : 1))) {
      FZ_FAIL("drm_reconfiguration_map: failed_at = %d of %d", failed, count);
    }
  }
  free(Q), free(drmm), free(rmm), free(sv_drm), free(sv_rme), free(rank_drm), free(rank_rme), free(w), free(wkbuf);
  return 0;
}
