/* fuzz_map.c: drm_map_work_size and drm_reconfiguration_map (and drm_gradient_work_size, drm_measure_gradient,
 * drm_climb_work_size, drm_climb at the first configuration) over every generated model, with random
 * specs (points, row counts and rows out of range, bad rtol), configuration counts (0,
 * negative), NaN/Inf/huge configurations, NULL optional and required outputs and short
 * workspaces. Outputs are blocks of exactly the documented size. */
#include "climb.h"
#include "fuzz_common.h"
#include "fuzz_models.h"
#include "gradient.h"
#include "map.h"

static const drm_model *const MODELS[] = {FUZZ_MODELS};
#define NMODELS ((int)(sizeof MODELS / sizeof MODELS[0]))

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);
int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size) {
  fz f;
  const drm_model *m;
  drm_map_spec spec;
  drm_data wk;
  double *wkbuf;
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
  need = drm_map_work_size(nulls == 1 ? NULL : m, nulls == 2 ? NULL : &spec);
  if (nulls == 1 || nulls == 2 || spec_bad) {
    if (need != 0) FZ_FAIL("drm_map_work_size = %zu for a bad spec", need);
  } else if (need == 0) {
    FZ_FAIL("drm_map_work_size = 0 for a good spec");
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
  wkbuf = malloc(drm_data_work_size(m) * sizeof(double));
  if (rank_drm == NULL || rank_rme == NULL || wkbuf == NULL) abort();
  if (drm_data_init(&wk, m, wkbuf, drm_data_work_size(m)) != DRM_OK) FZ_FAIL("drm_data_init");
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
  /* the gradient and the climb at the first configuration, with the same spec */
  {
    int kind = (int)(fz_u8(&f) % 4), method = (int)(fz_u8(&f) % 5), gshort = 0, cshort = 0, steps = -3;
    int q_ok = count > 0 && !bad_q, lim_ok = 1;
    size_t gneed = drm_gradient_work_size(m, &spec), gn = fz_nwork(&f, gneed, &gshort), cneed, cn;
    double *g = fz_out((size_t)nv), *gv = fz_out((size_t)nv), *gw = fz_out(gn);
    drm_climb_params cp;
    drm_ellipsoid e;
    if ((gneed == 0) != spec_bad) FZ_FAIL("drm_gradient_work_size = %zu, spec_bad %d", gneed, spec_bad);
    if (q_ok) {
      st = drm_measure_gradient(m, &wk, &spec, kind, method, Q, g, fz_u8(&f) & 1 ? NULL : gv, &e, gw, gn);
      fz_expect_error("drm_measure_gradient", st,
                      spec_bad || gshort || kind > 2 || method > 3 ||
                          !(isfinite(spec.rtol) && spec.rtol >= 0.0 && spec.rtol < 1.0),
                      "bad input");
      if (st == DRM_OK) fz_expect_finite("drm_measure_gradient", "grad", (size_t)nv, g);
    }
    memset(&cp, 0, sizeof cp);
    cp.kind = kind;
    cp.nheld = (int)(fz_u8(&f) % 4);
    for (i = 0; i < DRM_CLIMB_MAX_HELD; ++i) {
      cp.held_point[i] = (int)(fz_u8(&f) % (uint8_t)(np + 1));
      cp.held_row[i] = (int)(fz_u8(&f) % 7);
    }
    cp.gain = fz_chance(&f, 240) ? 1.0 : fz_double(&f);
    cp.max_step = 0.02;
    cp.min_step = 1e-3;
    cp.limit_margin = 1e-3;
    cp.iterations = (int)(fz_u8(&f) % 4);
    cneed = drm_climb_work_size(m, &spec, &cp);
    cn = fz_nwork(&f, cneed, &cshort);
    if (q_ok) {
      double *CQ = fz_out((size_t)nv * (size_t)(cp.iterations + 1)), *cm = fz_out((size_t)cp.iterations + 1);
      double *cd = fz_out((size_t)cp.iterations + 1), *cw = fz_out(cn);
      int held_bad = cp.nheld < 1 || kind > 2 || !(isfinite(cp.gain) && cp.gain > 0.0);
      for (i = 0; i < cp.nheld; ++i)
        if (cp.held_point[i] >= np || cp.held_row[i] > 5) held_bad = 1;
      for (i = 0; i < nv; ++i)
        if (!(Q[i] >= m->lower[i] && Q[i] <= m->upper[i])) lim_ok = 0;
      st = drm_climb(m, &wk, &spec, &cp, Q, CQ, cm, fz_u8(&f) & 1 ? NULL : cd, &steps, cw, cn);
      fz_expect_error("drm_climb", st,
                      spec_bad || cshort || held_bad || !lim_ok ||
                          !(isfinite(spec.rtol) && spec.rtol >= 0.0 && spec.rtol < 1.0),
                      "bad input");
      if (st == DRM_OK) {
        if (steps < 0 || steps > cp.iterations) FZ_FAIL("drm_climb: steps %d of %d", steps, cp.iterations);
        fz_expect_finite("drm_climb", "Q", (size_t)nv * (size_t)(steps + 1), CQ);
        fz_expect_finite("drm_climb", "measure", (size_t)steps + 1, cm);
      }
      free(CQ), free(cm), free(cd), free(cw);
    }
    free(g), free(gv), free(gw);
  }
  free(Q), free(drmm), free(rmm), free(sv_drm), free(sv_rme), free(rank_drm), free(rank_rme), free(w), free(wkbuf);
  return 0;
}
