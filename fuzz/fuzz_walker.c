/* fuzz_walker.c: the walking humanoid's calls (walker.h): drm_walker_work_size on damaged tables,
 * drm_walker_init with damaged parameters, short buffers at any double's address; drm_walker_reset with bad
 * sides and NaN states; then drm_walker_step, drm_walker_integrate, drm_walker_points,
 * drm_walker_swap_map, drm_walker_get_state on random postures, and drm_walker_contact_law on
 * random problems. The walker tables are the generated ones (fuzz_models.h). */
#include "fuzz_common.h"
#include "fuzz_models.h"

#if defined(FUZZ_WALKER_MODELS)
#include "walker.h"

static const drm_walker_model *const WALKERS[] = {FUZZ_WALKER_MODELS};
#define NWALKERS ((int)(sizeof WALKERS / sizeof WALKERS[0]))

static void expect_finite_state(const char *fn, const drm_walker_state *s) {
  if (s->fell) return;
  fz_expect_finite(fn, "state.q", (size_t)s->nv, s->q);
  fz_expect_finite(fn, "state.qd", (size_t)s->nv, s->qd);
  fz_expect_finite(fn, "state.t", 1, &s->t);
  fz_expect_finite(fn, "state.energy", 1, &s->energy);
}

static void mutate_params(fz *f, drm_walker_params *p, int nv) {
  int n = fz_u8(f) % 4, i;
  for (i = 0; i < n; ++i) {
    uint8_t which = fz_u8(f) % 24;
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
      p->substeps = c < 200 ? 1 + c % 8 : (c % 2 ? 0 : (int)fz_u32(f) | (int)0x80000000);
      if (c == 255) p->substeps = 10001;
      break;
    }
    case 7: p->v_d = v; break;
    case 8: p->head_z = v; break;
    case 9: p->head_min_z = v; break;
    case 10: p->target_mode = (int)(fz_u8(f) % 4) - 1; break; /* -1 and 2 are invalid */
    case 11: p->target_lead = v; break;
    case 12: p->resync_at_swap = (int)(fz_u8(f) % 4) - 1; break;
    case 13: p->swap_rule = (int)(fz_u8(f) % 5) - 1; break;
    case 14: p->limits = (int)(fz_u8(f) % 4) - 1; break;
    case 15: p->lower[fz_u8(f) % nv] = v; break;
    case 16: p->upper[fz_u8(f) % nv] = v; break;
    case 17: p->erp = v; break;
    case 18: p->solver_tol = v; break;
    case 19: p->solver_iter = (int)(fz_u8(f) % 40) - 2; break;
    case 20: p->solver_reg = v; break;
    case 21: p->amp_f6 = v; break;
    case 22: p->k_ankle = v; break;
    case 23: p->fault = (int)(fz_u8(f) % 6) - 1; break;
    default: break;
    }
  }
}

static int params_bad(const drm_walker_params *p, int nv) {
  int i, bad = 0;
  for (i = 0; i < 3; ++i) bad |= !isfinite(p->kp[i]);
  for (i = 0; i < nv; ++i) bad |= isnan(p->lower[i]) || isnan(p->upper[i]) || !(p->lower[i] < p->upper[i]);
  bad |= !isfinite(p->amp_f5) || !isfinite(p->amp_w11) || !isfinite(p->v_d) || !isfinite(p->head_z) ||
         !isfinite(p->head_min_z) || !isfinite(p->target_lead) || !isfinite(p->amp_f6);
  bad |= !(isfinite(p->period) && p->period > 0.0) || !(isfinite(p->mu) && p->mu >= 0.0);
  bad |= !(isfinite(p->dt_control) && p->dt_control >= 1e-6 && p->dt_control <= 1.0) || p->substeps < 1 ||
         p->substeps > 10000;
  bad |= (p->target_mode != DRM_WALKER_TARGET_CLOCK && p->target_mode != DRM_WALKER_TARGET_STEP) ||
         (p->resync_at_swap != 0 && p->resync_at_swap != 1) || p->swap_rule < 0 || p->swap_rule > 2 ||
         (p->limits != 0 && p->limits != 1);
  bad |= !(isfinite(p->erp) && p->erp >= 0.0 && p->erp < 1.0) || !(isfinite(p->solver_tol) && p->solver_tol > 0.0) ||
         p->solver_iter < 1 || !(isfinite(p->solver_reg) && p->solver_reg >= 0.0 && p->solver_reg < 1.0);
  bad |= !(isfinite(p->k_ankle) && p->k_ankle >= 0.0) || p->fault < 0 || p->fault > DRM_WALKER_FAULT_PULL;
  return bad;
}

static void law(fz *f) {
  int k = (int)(fz_u8(f) % 5) - 1, n = 2 + (k > 0 ? k : 1), i, j, r, bad = 0;
  double J[5 * 6], W[25], b[5], p[5], mu = fz_double(f);
  for (i = 0; i < n * 6; ++i) J[i] = fz_chance(f, 8) ? fz_double(f) : tanh(fz_double(f));
  for (i = 0; i < n; ++i)
    for (j = 0; j < n; ++j) {
      double s = 0.0;
      for (r = 0; r < 6; ++r) s += J[i + r * n] * J[j + r * n];
      W[i + j * n] = s;
    }
  for (i = 0; i < n; ++i) b[i] = fz_double(f);
  for (i = 0; i < n * n; ++i) bad |= !isfinite(W[i]);
  for (i = 0; i < n; ++i) bad |= !isfinite(b[i]);
  r = drm_walker_contact_law(k, W, b, mu, p);
  fz_expect_error("drm_walker_contact_law", r, bad || k < 1 || k > 3 || !(isfinite(mu) && mu >= 0.0), "bad input");
  if (r == DRM_OK) {
    fz_expect_finite("drm_walker_contact_law", "p", (size_t)n, p);
    for (i = 2; i < n; ++i)
      if (p[i] < 0.0) FZ_FAIL("drm_walker_contact_law: a normal impulse pulls (%g)", p[i]);
  } else if (r != DRM_ERR_NO_CONVERGENCE) {
    fz_status_known("drm_walker_contact_law", r);
  }
}

static void run(fz *f, const drm_walker_model *wm) {
  drm_walker_params p;
  drm_walker *w = NULL;
  drm_walker_state s;
  drm_walker_model broken;
  size_t need, nwork;
  double *block;
  const drm_walker_model *use = wm;
  double q[DRM_WALKER_MAX_NV], qd[DRM_WALKER_MAX_NV], tau[DRM_WALKER_MAX_NV], qn[DRM_WALKER_MAX_NV],
      qdn[DRM_WALKER_MAX_NV], *P;
  int st, i, short_ws = 0, off, nulls = fz_u8(f) & 0x1f, bad = 0, side, steps, nv = wm->model->nv;
  drm_walker_default_params(wm, &p);
  if (fz_chance(f, 96)) mutate_params(f, &p, nv);
  if (fz_chance(f, 8)) {
    /* a damaged table: an index out of range must make the size 0 */
    broken = *wm;
    switch (fz_u8(f) % 4) {
    case 0: broken.head_point = wm->model->npoints; break;
    case 1: broken.root[fz_u8(f) % 4] = -1; break;
    case 2: broken.ncontacts = DRM_WALKER_MAX_CONTACTS + 1; break;
    default: broken.swap_link = nv; break;
    }
    use = &broken;
    if (drm_walker_work_size(use) != 0) FZ_FAIL("drm_walker_work_size accepted a damaged table");
  }
  need = drm_walker_work_size(use);
  nwork = fz_nwork(f, need, &short_ws);
  off = fz_u8(f) % 4; /* any double's address, not only a 16-byte aligned one */
  block = (double *)malloc(((size_t)off + nwork + 1) * sizeof(double));
  if (block == NULL) abort();
  st = drm_walker_init(nulls == 1 ? NULL : block + off, nwork, nulls == 2 ? NULL : use, nulls == 3 ? NULL : &p,
                       nulls == 4 ? NULL : &w);
  fz_expect_error("drm_walker_init", st,
                  need == 0 || short_ws || (nulls >= 1 && nulls <= 4) || params_bad(&p, nv), "bad input");
  if (st != DRM_OK) {
    free(block);
    return;
  }
  /* a posture near standing (the feet may start under the floor: refused), or anything */
  for (i = 0; i < DRM_WALKER_MAX_NV; ++i) {
    double a = fz_double(f), b = fz_double(f);
    int wild = fz_chance(f, 8);
    q[i] = wild ? a : 0.02 * tanh(a);
    qd[i] = wild ? b : 0.1 * tanh(b);
    if (i < nv && (!isfinite(q[i]) || !isfinite(qd[i]))) bad = 1;
  }
  q[2] = fabs(q[2]); /* the root off the floor, mostly */
  side = (int)(fz_u8(f) % 4) - 1;
  st = drm_walker_reset(w, nulls == 5 ? NULL : q, nulls == 6 ? NULL : qd, side);
  if (st == DRM_ERR_DOMAIN && !(side < 0 || side > 1)) { /* a foot under the floor */
    free(block);
    return;
  }
  fz_expect_error("drm_walker_reset", st, bad || side < 0 || side > 1 || nulls == 5 || nulls == 6, "bad input");
  if (st != DRM_OK) {
    free(block);
    return;
  }
  P = fz_out(3 * (size_t)wm->model->npoints);
  for (steps = fz_u8(f) % 3; steps > 0; --steps) {
    st = drm_walker_step(w);
    fz_status_known("drm_walker_step", st);
    if (drm_walker_get_state(w, &s) != DRM_OK) FZ_FAIL("drm_walker_get_state");
    if (st == DRM_OK) expect_finite_state("drm_walker_step", &s);
    if (st == DRM_OK && !s.fell && s.min_normal_impulse < 0.0 && p.fault != DRM_WALKER_FAULT_PULL)
      FZ_FAIL("drm_walker_step: a contact pulled (%g)", s.min_normal_impulse);
  }
  for (i = 0; i < nv; ++i) tau[i] = fz_double(f);
  st = drm_walker_integrate(w, tau, fz_double(f) * 1e-3, (int)(fz_u8(f) % 6) - 1);
  fz_status_known("drm_walker_integrate", st);
  if (st == DRM_OK && drm_walker_get_state(w, &s) == DRM_OK) expect_finite_state("drm_walker_integrate", &s);
  st = drm_walker_points(w, nulls == 7 ? NULL : P);
  fz_expect_error("drm_walker_points", st, nulls == 7, "NULL");
  if (st == DRM_OK) fz_expect_finite("drm_walker_points", "P", 3 * (size_t)wm->model->npoints, P);
  bad = 0;
  for (i = 0; i < nv; ++i) {
    q[i] = 0.02 * tanh(fz_double(f)), qd[i] = fz_double(f);
    if (!isfinite(q[i]) || !isfinite(qd[i])) bad = 1;
  }
  st = drm_walker_swap_map(w, q, qd, qn, qdn);
  if (st != DRM_ERR_OVERFLOW) fz_expect_error("drm_walker_swap_map", st, bad, "NaN or Inf");
  if (st == DRM_OK) {
    fz_expect_finite("drm_walker_swap_map", "qn", (size_t)nv, qn);
    fz_expect_finite("drm_walker_swap_map", "qdn", (size_t)nv, qdn);
  }
  fz_expect_error("drm_walker_get_state", drm_walker_get_state(w, NULL), 1, "NULL");
  law(f);
  free(P);
  free(block);
}
#endif

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);
int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size) {
#if defined(FUZZ_WALKER_MODELS)
  fz f;
  f.p = data;
  f.n = size;
  run(&f, WALKERS[(size > 0 ? data[0] : 0) % NWALKERS]);
#else
  (void)data, (void)size;
#endif
  return 0;
}
