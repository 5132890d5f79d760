/* test_walker_contact.c: cmocka tests of runtime/walker_contact.c: one group's contact law
 * (through drm_walker_contact_law) against Coulomb's conditions on random problems. */
#include "test_common.h"

#ifdef HAVE_WALKER
/* the contact law of one group: random problems, each answer checked against Coulomb's law */
static void test_walker_contact_law(void **state) {
  uint64_t seed = 5;
  int trial, found = 0;
  (void)state;
  for (trial = 0; trial < 3000; ++trial) {
    int k = 1 + trial % 3, n = 2 + k, i, j, r;
    double J[5 * 6], W[25], b[5], p[5], u[5], mu = 0.3 + 0.5 * (lcg_state_next(&seed) + 1.0), S = 0.0, pt, ut;
    double scale = 0.0;
    fill_random(&seed, (size_t)(n * 6), J);
    for (i = 0; i < n; ++i)
      for (j = 0; j < n; ++j) {
        double s = 0.0;
        for (r = 0; r < 6; ++r) s += J[i + r * n] * J[j + r * n];
        W[i + j * n] = s;
      }
    fill_random(&seed, (size_t)n, b);
    for (i = 0; i < n; ++i) scale = fmax(scale, fabs(b[i]));
    if (drm_walker_contact_law(k, W, b, mu, p) != DRM_OK) continue;
    ++found;
    for (i = 0; i < n; ++i) {
      double s = b[i];
      for (j = 0; j < n; ++j) s += W[i + j * n] * p[j];
      u[i] = s;
    }
    for (i = 2; i < n; ++i) {
      assert_true(p[i] >= 0.0);
      assert_true(u[i] >= -1e-9 * scale);
      assert_true(fabs(p[i] * u[i]) <= 1e-9 * scale * (1.0 + fabs(p[i])));
      S += p[i];
    }
    pt = sqrt(p[0] * p[0] + p[1] * p[1]);
    ut = sqrt(u[0] * u[0] + u[1] * u[1]);
    assert_true(pt <= mu * S * (1.0 + 1e-12) + 1e-300);
    if (pt < mu * S * (1.0 - 1e-9))
      assert_true(ut <= 1e-9 * scale); /* inside the cone: sticking */
    else if (ut > 1e-9 * scale)
      assert_true(p[0] * u[0] + p[1] * u[1] <= -(1.0 - 1e-9) * pt * ut); /* on its edge: against the slip */
  }
  assert_true(found > 2900); /* a Painleve-like case without a solution is rare */
  assert_int_equal(drm_walker_contact_law(0, NULL, NULL, 0.5, NULL), DRM_ERR_NULL);
}

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_walker_contact_law),
  };
  return cmocka_run_group_tests(tests, NULL, NULL);
}
#else
/* no walker table generated: nothing to test */
int main(void) { return 0; }
#endif
