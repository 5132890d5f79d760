/* test_walker.c: cmocka tests of runtime/walker.c, the walker's public API and its parameters:
 * the defaults are the walker table's, the table's start posture stands, the parameters' table is
 * what drm_walker_init enforces, and bad arguments get statuses. */
#include "test_common.h"

#ifdef HAVE_WALKER
/* bad arguments: each a status, nothing written */
static void test_walker_refuses_bad_arguments(void **state) {
  const drm_walker_model *wm = &drm_walker_model_humanoid_r_ext;
  drm_walker_params p;
  drm_walker *w = NULL;
  size_t nb = drm_walker_work_size(wm);
  double *buf = malloc(nb * sizeof(double));
  double q[DRM_WALKER_MAX_NV] = {0}, qd[DRM_WALKER_MAX_NV] = {0};
  (void)state;
  assert_non_null(buf);
  assert_int_equal(drm_walker_work_size(NULL), 0);
  drm_walker_default_params(wm, &p);
  assert_int_equal(drm_walker_init(buf, nb - 1, wm, &p, &w), DRM_ERR_WORKSPACE);
  p.dt_control = 1e-300;
  assert_int_equal(drm_walker_init(buf, nb, wm, &p, &w), DRM_ERR_DOMAIN);
  drm_walker_default_params(wm, &p);
  p.lower[7] = p.upper[7];
  assert_int_equal(drm_walker_init(buf, nb, wm, &p, &w), DRM_ERR_DOMAIN);
  drm_walker_default_params(wm, &p);
  p.erp = 1.0;
  assert_int_equal(drm_walker_init(buf, nb, wm, &p, &w), DRM_ERR_DOMAIN);
  drm_walker_default_params(wm, &p);
  assert_int_equal(drm_walker_init(buf, nb, wm, &p, &w), DRM_OK);
  assert_int_equal(drm_walker_reset(w, q, qd, 2), DRM_ERR_DOMAIN);
  q[2] = -0.01; /* the supporting foot 1 cm under the floor */
  assert_int_equal(drm_walker_reset(w, q, qd, 0), DRM_ERR_DOMAIN);
  q[2] = 0.0;
  qd[3] = NAN;
  assert_int_equal(drm_walker_reset(w, q, qd, 0), DRM_ERR_NONFINITE);
  assert_int_equal(drm_walker_integrate(w, q, -1.0, 1), DRM_ERR_DOMAIN);
  free(buf);
}

/* drm_walker_default_params: the table's defaults field by field, the model's ranges, and
 * parameters drm_walker_init takes; without a table the robot's part is zero and init refuses it */
static void test_walker_defaults_come_from_the_table(void **state) {
  const drm_walker_model *wm = &drm_walker_model_humanoid_r_ext;
  const drm_walker_defaults *d = &wm->defaults;
  drm_walker_params p;
  drm_walker *w = NULL;
  size_t nb = drm_walker_work_size(wm);
  double *buf = malloc(nb * sizeof(double));
  int i;
  (void)state;
  assert_non_null(buf);
  drm_walker_default_params(wm, &p);
  assert_memory_equal(p.kp, d->kp, sizeof p.kp);
  assert_true(p.amp_f5 == d->amp_f5 && p.amp_w11 == d->amp_w11 && p.period == d->period && p.mu == d->mu);
  assert_true(p.dt_control == d->dt_control && p.v_d == d->v_d && p.head_x0 == d->head_x0);
  assert_true(p.head_z == d->head_z && p.head_y == d->head_y && p.head_min_z == d->head_min_z);
  assert_true(p.target_mode == d->target_mode && p.target_lead == d->target_lead);
  assert_true(p.resync_at_swap == d->resync_at_swap && p.swap_rule == d->swap_rule);
  assert_true(p.amp_f6 == d->amp_f6 && p.period_f6 == d->period_f6 && p.phase_f6 == d->phase_f6);
  assert_true(p.amp_f7 == d->amp_f7 && p.phase_f7 == d->phase_f7 && p.k_ankle == d->k_ankle);
  assert_true(p.ankle_rest == d->ankle_rest && p.k_trunk == d->k_trunk);
  assert_int_equal(p.limits, 1);
  assert_int_equal(p.fault, DRM_WALKER_FAULT_NONE);
  for (i = 0; i < wm->model->nv; ++i)
    assert_true(p.lower[i] == wm->model->lower[i] && p.upper[i] == wm->model->upper[i]);
  for (; i < DRM_WALKER_MAX_NV; ++i) assert_true(p.lower[i] == -HUGE_VAL && p.upper[i] == HUGE_VAL);
  assert_int_equal(drm_walker_init(buf, nb, wm, &p, &w), DRM_OK);
  drm_walker_default_params(NULL, &p);
  assert_true(p.kp[2] == 0.0 && p.period == 0.0 && p.substeps > 0 && p.lower[0] == -HUGE_VAL);
  assert_int_equal(drm_walker_init(buf, nb, wm, &p, &w), DRM_ERR_DOMAIN);
  drm_walker_default_params(wm, NULL); /* nothing to write: no crash */
  free(buf);
}

/* the table's start: q0 is start_factor times start_value, every name set; at q0 the walker
 * starts with the supporting foot flat on the floor and the floating foot in the air */
static void test_walker_start_posture(void **state) {
  const drm_walker_model *wm = &drm_walker_model_humanoid_r_ext;
  const drm_model *m = wm->model;
  double q[DRM_WALKER_MAX_NV] = {0}, qd[DRM_WALKER_MAX_NV] = {0}, P[3 * 64], *buf;
  drm_walker *w;
  drm_walker_state s;
  int i, j, c;
  (void)state;
  assert_true(wm->nstart > 0 && wm->start_name && wm->start_value && wm->start_factor && wm->q0);
  for (j = 0; j < wm->nstart; ++j) {
    int sets = 0;
    assert_non_null(wm->start_name[j]);
    assert_true(strlen(wm->start_name[j]) > 0);
    for (i = 0; i < m->nv; ++i) sets += wm->start_factor[i + j * m->nv] != 0.0;
    assert_true(sets > 0);
  }
  /* the sum in the values' order, as codegen takes it: the same doubles */
  for (j = 0; j < wm->nstart; ++j)
    for (i = 0; i < m->nv; ++i)
      if (wm->start_factor[i + j * m->nv] != 0.0) q[i] += wm->start_factor[i + j * m->nv] * wm->start_value[j];
  assert_memory_equal(q, wm->q0, sizeof(double) * (size_t)m->nv);
  w = walker_at_start(&buf, NULL);
  assert_int_equal(drm_walker_reset(w, wm->q0, qd, 0), DRM_OK);
  assert_int_equal(drm_walker_get_state(w, &s), DRM_OK);
  assert_memory_equal(s.q, wm->q0, sizeof(double) * (size_t)m->nv);
  assert_true(m->npoints <= 64);
  assert_int_equal(drm_walker_points(w, P), DRM_OK);
  for (c = 0; c < wm->ncontacts; ++c) {
    double z = P[2 + 3 * wm->contact_point[c]];
    if (wm->contact_foot[c] == 0)
      assert_true(fabs(z) < 1e-9);
    else
      assert_true(z > 0.0);
  }
  free(buf);
}

/* the parameters' table: every field of drm_walker_params once, in order; each range is what
 * drm_walker_init enforces, at its ends (on an end and one double either side; NaN: refused) */
static void test_walker_param_table(void **state) {
  const drm_walker_model *wm = &drm_walker_model_humanoid_r_ext;
  drm_walker_param_range r;
  drm_walker_params p0, p;
  drm_walker *w = NULL;
  size_t nb = drm_walker_work_size(wm), end = 0;
  double *buf = malloc(nb * sizeof(double));
  int n = drm_walker_param_count(), nv = wm->model->nv, i, j, k;
  (void)state;
  assert_non_null(buf);
  assert_true(n > 0);
  assert_int_equal(drm_walker_param_info(0, NULL), DRM_ERR_NULL);
  assert_int_equal(drm_walker_param_info(-1, &r), DRM_ERR_DIM);
  assert_int_equal(drm_walker_param_info(n, &r), DRM_ERR_DIM);
  drm_walker_default_params(wm, &p0);
  assert_int_equal(drm_walker_init(buf, nb, wm, &p0, &w), DRM_OK);
  for (i = 0; i < n; ++i) {
    int real, limits, at;
    assert_int_equal(drm_walker_param_info(i, &r), DRM_OK);
    assert_non_null(r.name);
    real = r.kind == DRM_WALKER_PARAM_REAL || r.kind == DRM_WALKER_PARAM_LIMITS;
    limits = r.kind == DRM_WALKER_PARAM_LIMITS;
    /* in the struct's order, none overlapping the last, nothing but padding between them */
    assert_true(r.offset >= end && r.offset - end < sizeof(double));
    end = r.offset + (real ? sizeof(double) : sizeof(int)) * (size_t)r.count;
    assert_true((r.kind == DRM_WALKER_PARAM_CHOICE) == (r.choices != NULL));
    for (j = 0; j < i; ++j) {
      drm_walker_param_range o;
      assert_int_equal(drm_walker_param_info(j, &o), DRM_OK);
      assert_true(strcmp(o.name, r.name) != 0);
    }
    /* the field's last value the check reads */
    at = (r.count < nv ? r.count : nv) - 1;
    if (real) {
      int lower = r.offset == offsetof(drm_walker_params, lower);
      int upper = r.offset == offsetof(drm_walker_params, upper);
      double x[7];
      int ok[7], nx = 0;
      /* a real range never takes an infinity; a joint range's side may, where the range still holds a point */
      if (!limits) assert_true((r.lo_open || isfinite(r.lo)) && (r.hi_open || isfinite(r.hi)));
      x[nx] = NAN, ok[nx++] = 0;
      x[nx] = r.lo, ok[nx++] = !r.lo_open && !(limits && upper);
      x[nx] = r.hi, ok[nx++] = !r.hi_open && !(limits && lower);
      if (isfinite(r.lo)) {
        x[nx] = nextafter(r.lo, -HUGE_VAL), ok[nx++] = 0;
        x[nx] = nextafter(r.lo, HUGE_VAL), ok[nx++] = 1;
      }
      if (isfinite(r.hi)) {
        x[nx] = nextafter(r.hi, HUGE_VAL), ok[nx++] = 0;
        x[nx] = nextafter(r.hi, -HUGE_VAL), ok[nx++] = 1;
      }
      for (k = 0; k < nx; ++k) {
        p = p0;
        ((double *)(void *)((char *)&p + r.offset))[at] = x[k];
        assert_int_equal(drm_walker_init(buf, nb, wm, &p, &w), ok[k] ? DRM_OK : DRM_ERR_DOMAIN);
      }
    } else {
      int v[4], ok[4];
      assert_true(!r.lo_open && !r.hi_open && (double)(int)r.lo == r.lo && (double)(int)r.hi == r.hi);
      v[0] = (int)r.lo, ok[0] = 1;
      v[1] = (int)r.hi, ok[1] = 1;
      v[2] = (int)r.lo - 1, ok[2] = 0;
      v[3] = (int)r.hi + 1, ok[3] = 0;
      for (k = 0; k < 4; ++k) {
        p = p0;
        ((int *)(void *)((char *)&p + r.offset))[at] = v[k];
        assert_int_equal(drm_walker_init(buf, nb, wm, &p, &w), ok[k] ? DRM_OK : DRM_ERR_DOMAIN);
      }
    }
  }
  /* the last field is the last entry */
  assert_string_equal(r.name, "fault");
  assert_true(end <= sizeof(drm_walker_params) && sizeof(drm_walker_params) - end < sizeof(double));
  free(buf);
}

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_walker_refuses_bad_arguments),
      cmocka_unit_test(test_walker_defaults_come_from_the_table),
      cmocka_unit_test(test_walker_start_posture),
      cmocka_unit_test(test_walker_param_table),
  };
  return cmocka_run_group_tests(tests, NULL, NULL);
}
#else
/* no walker table generated: nothing to test */
int main(void) { return 0; }
#endif
