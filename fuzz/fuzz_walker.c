/* fuzz_walker.c: the walking humanoid's calls (walker.h): drm_walker_size, drm_walker_init with
 * damaged parameters, short or misaligned buffers and wrong models; drm_walker_reset with bad
 * modes, sides and NaN states; then drm_walker_step, drm_walker_integrate_fixed,
 * drm_walker_points, drm_walker_impact, drm_walker_swap_map and drm_walker_get_state on random
 * postures. The walker's model is the first generated one drm_walker_size accepts. */
#include "fuzz_common.h"
#include "fuzz_models.h"

#if defined(__has_include)
#if __has_include("walker.h")
#define FUZZ_HAVE_WALKER 1
#endif
#endif

#ifdef FUZZ_HAVE_WALKER
#include "walker.h"

static const drm_model *const MODELS[] = {FUZZ_MODELS};
#define NMODELS ((int)(sizeof MODELS / sizeof MODELS[0]))

static void expect_finite_state(const char *fn, const drm_walker_state *s) {
  if (s->fell) return;
  fz_expect_finite(fn, "state.q", DRM_WALKER_NV, s->q);
  fz_expect_finite(fn, "state.qd", DRM_WALKER_NV, s->qd);
  fz_expect_finite(fn, "state.t", 1, &s->t);
}

static void mutate_params(fz *f, drm_walker_params *p) {
  int n = fz_u8(f) % 4, i;
  for (i = 0; i < n; ++i) {
    uint8_t which = fz_u8(f) % 21;
    double v = fz_double(f);
    switch (which) {
    case 0: p->kp[fz_u8(f) % 3] = v; break;
    case 1: p->amp_f5 = v; break;
    case 2: p->amp_w11 = v; break;
    case 3: p->period = v; break;
    case 4: p->mu = v; break;
    case 5: p->dt_control = fabs(v) > 0.05 ? v * 1e-3 : v; break;
    case 6: { /* substeps: out of range or small (a valid large count is only slow) */
      uint8_t c = fz_u8(f);
      p->substeps = c < 200 ? 1 + c % 64 : (c % 2 ? 0 : (int)fz_u32(f) | (int)0x80000000);
      if (c == 255) p->substeps = 100001;
      break;
    }
    case 7: p->v_d = v; break;
    case 8: p->head_x0 = v; break;
    case 9: p->head_z = v; break;
    case 10: p->head_y = v; break;
    case 11: p->head_min_z = v; break;
    case 12: p->baumgarte = v; break;
    case 13: p->t_event_tol = v; break;
    case 14: p->strike_ahead = v; break;
    case 15: p->integrator = (int)(fz_u8(f) % 4) - 1; break; /* -1 and 2 are invalid */
    case 16: p->k_toe = v; break;
    case 17: p->toe_min = v; break;
    case 18: p->target_mode = (int)(fz_u8(f) % 4) - 1; break; /* -1 and 2 are invalid */
    case 19: p->target_lead = v; break;
    case 20: p->resync_at_swap = (int)(fz_u8(f) % 4) - 1; break;
    default: break;
    }
  }
}

static int params_bad(const drm_walker_params *p) {
  int i, bad = 0;
  for (i = 0; i < 3; ++i) bad |= !isfinite(p->kp[i]);
  bad |= !isfinite(p->amp_f5) || !isfinite(p->amp_w11) || !isfinite(p->v_d) || !isfinite(p->head_x0) ||
         !isfinite(p->head_z) || !isfinite(p->head_y) || !isfinite(p->head_min_z);
  bad |= !(isfinite(p->period) && p->period > 0.0) || !(isfinite(p->mu) && p->mu >= 0.0);
  bad |= !(isfinite(p->dt_control) && p->dt_control > 0.0) || p->substeps < 1;
  bad |= !(isfinite(p->baumgarte) && p->baumgarte >= 0.0) || !(isfinite(p->t_event_tol) && p->t_event_tol > 0.0);
  bad |= !isfinite(p->strike_ahead) || (p->integrator != DRM_WALKER_RK4 && p->integrator != DRM_WALKER_EULER);
  bad |= !(isfinite(p->k_toe) && p->k_toe >= 0.0) || !(isfinite(p->toe_min) && p->toe_min <= 0.0);
  bad |= (p->target_mode != DRM_WALKER_TARGET_CLOCK && p->target_mode != DRM_WALKER_TARGET_STEP) ||
         !isfinite(p->target_lead) || (p->resync_at_swap != 0 && p->resync_at_swap != 1);
  return bad;
}

static void run(fz *f, const drm_model *wm) {
  drm_walker_params p;
  drm_walker *w = NULL;
  drm_walker_state s;
  size_t need, nbytes;
  unsigned char *block;
  double q[DRM_WALKER_NV], qd[DRM_WALKER_NV], tau[DRM_WALKER_NV], qn[DRM_WALKER_NV], qdn[DRM_WALKER_NV], *P;
  int st, i, short_ws = 0, off, nulls = fz_u8(f) & 0x1f, bad = 0, mode, side, steps;
  const drm_model *m = wm;
  drm_walker_default_params(&p);
  if (fz_chance(f, 96)) mutate_params(f, &p);
  if (fz_chance(f, 8)) m = MODELS[fz_u8(f) % NMODELS]; /* a model the walker may not take */
  need = drm_walker_size(m);
  if (m->nv != DRM_WALKER_NV && need != 0) FZ_FAIL("drm_walker_size(%s) = %zu", m->name, need);
  nbytes = fz_nwork(f, need, &short_ws);
  off = fz_u8(f) % 16;
  block = (unsigned char *)malloc((size_t)off + nbytes + 1);
  if (block == NULL) abort();
  st = drm_walker_init(nulls == 1 ? NULL : block + off, nbytes, nulls == 2 ? NULL : m, nulls == 3 ? NULL : &p,
                       nulls == 4 ? NULL : &w);
  fz_expect_error("drm_walker_init", st,
                  need == 0 || short_ws || (nulls >= 1 && nulls <= 4) || params_bad(&p), "bad input");
  if (st != DRM_OK) {
    free(block);
    return;
  }
  /* a posture near the model's zero (standing), or anything */
  for (i = 0; i < DRM_WALKER_NV; ++i) {
    double a = fz_double(f), b = fz_double(f);
    int wild = fz_chance(f, 8);
    q[i] = wild ? a : 0.02 * tanh(a);
    qd[i] = wild ? b : 0.1 * tanh(b);
    if (!isfinite(q[i]) || !isfinite(qd[i])) bad = 1;
  }
  mode = (int)(fz_u8(f) % 6) - 1;
  side = (int)(fz_u8(f) % 4) - 1;
  st = drm_walker_reset(w, nulls == 5 ? NULL : q, nulls == 6 ? NULL : qd, mode, side);
  fz_expect_error("drm_walker_reset", st, bad || mode < 0 || mode > 3 || side < 0 || side > 1 || nulls == 5 || nulls == 6,
                  "bad input");
  if (st != DRM_OK) {
    free(block);
    return;
  }
  P = fz_out(3 * (size_t)wm->npoints);
  for (steps = fz_u8(f) % 3; steps > 0; --steps) {
    st = drm_walker_step(w);
    fz_status_known("drm_walker_step", st);
    if (drm_walker_get_state(w, &s) != DRM_OK) FZ_FAIL("drm_walker_get_state");
    if (st == DRM_OK) expect_finite_state("drm_walker_step", &s);
  }
  for (i = 0; i < DRM_WALKER_NV; ++i) tau[i] = fz_double(f);
  st = drm_walker_integrate_fixed(w, tau, fz_double(f) * 1e-3, (int)(fz_u8(f) % 6) - 1);
  fz_status_known("drm_walker_integrate_fixed", st);
  if (st == DRM_OK && drm_walker_get_state(w, &s) == DRM_OK) expect_finite_state("drm_walker_integrate_fixed", &s);
  st = drm_walker_points(w, nulls == 7 ? NULL : P);
  fz_expect_error("drm_walker_points", st, nulls == 7, "NULL");
  if (st == DRM_OK) fz_expect_finite("drm_walker_points", "P", 3 * (size_t)wm->npoints, P);
  st = drm_walker_impact(w, (int)(fz_u8(f) % (uint8_t)(wm->npoints + 3)) - 1, (int)(fz_u8(f) % 10) - 1);
  fz_status_known("drm_walker_impact", st);
  bad = 0;
  for (i = 0; i < DRM_WALKER_NV; ++i) {
    q[i] = 0.02 * tanh(fz_double(f)), qd[i] = fz_double(f);
    if (!isfinite(q[i]) || !isfinite(qd[i])) bad = 1;
  }
  st = drm_walker_swap_map(w, q, qd, qn, qdn);
  fz_expect_error("drm_walker_swap_map", st, bad, "NaN or Inf");
  if (st == DRM_OK) {
    fz_expect_finite("drm_walker_swap_map", "qn", DRM_WALKER_NV, qn);
    fz_expect_finite("drm_walker_swap_map", "qdn", DRM_WALKER_NV, qdn);
  }
  fz_expect_error("drm_walker_get_state", drm_walker_get_state(w, NULL), 1, "NULL");
  free(P);
  free(block);
}
#endif

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);
int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size) {
#ifdef FUZZ_HAVE_WALKER
  static const drm_model *wm = NULL;
  static int looked = 0;
  fz f;
  int i;
  if (!looked) {
    for (i = 0; i < NMODELS && wm == NULL; ++i)
      if (drm_walker_size(MODELS[i]) > 0) wm = MODELS[i];
    looked = 1;
  }
  if (wm == NULL) return 0;
  f.p = data;
  f.n = size;
  run(&f, wm);
#else
  (void)data, (void)size;
#endif
  return 0;
}
