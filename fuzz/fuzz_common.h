/* fuzz_common.h: what every libFuzzer harness here shares.
 *
 * A reader that turns the fuzzer's bytes into dimensions, doubles, flags and choices, biased
 * towards the values that break numerical code (0, -1, DRM_MAX_DIM + 1, NaN, Inf, 1e308,
 * subnormals), and the checks every harness makes of every call:
 *   - the status is DRM_OK or one of enum drm_status (every bad input gets a status code);
 *   - an input holding NaN or Inf, a dimension out of range, a NULL required pointer or a
 *     workspace shorter than the *_work_size() query never gives DRM_OK;
 *   - on DRM_OK every output is finite.
 * Buffers are heap blocks of exactly the size the header promises, so ASan sees any overrun.
 * Exhausted input reads as zeros, so every byte string is a valid test case. */
#ifndef DRM_FUZZ_COMMON_H
#define DRM_FUZZ_COMMON_H

#include <float.h>
#include <limits.h>
#include <math.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "status.h"

typedef struct fz {
  const uint8_t *p;
  size_t n;
} fz;

static inline uint8_t fz_u8(fz *f) {
  uint8_t v = 0;
  if (f->n > 0) {
    v = f->p[0];
    ++f->p;
    --f->n;
  }
  return v;
}

static inline uint32_t fz_u32(fz *f) {
  uint32_t v = 0;
  int i;
  for (i = 0; i < 4; ++i) v = (v << 8) | fz_u8(f);
  return v;
}

/* true with probability about num/256 */
static inline int fz_chance(fz *f, int num) { return fz_u8(f) < num; }

/* a dimension: mostly lo..hi, sometimes one of the out-of-range values */
static inline int fz_dim(fz *f, int lo, int hi) {
  uint8_t c = fz_u8(f);
  if (c < 232) return lo + (int)(c % (uint8_t)(hi - lo + 1));
  switch (c % 8) {
  case 0: return 0;
  case 1: return -1;
  case 2: return DRM_MAX_DIM + 1;
  case 3: return INT_MIN;
  case 4: return INT_MAX;
  case 5: return -(int)(fz_u32(f) & 0x7fffffff);
  case 6: return hi; /* callers reach DRM_MAX_DIM itself where the cost allows */
  default: { /* any int outside 1..DRM_MAX_DIM (a large valid one would only be slow) */
    int v = (int)fz_u32(f);
    return (v >= 1 && v <= DRM_MAX_DIM) ? DRM_MAX_DIM + v : v;
  }
  }
}

static inline int fz_dim_valid(int d) { return d >= 1 && d <= DRM_MAX_DIM; }

static inline double fz_double(fz *f) {
  uint8_t c = fz_u8(f);
  if (c < 160) return ((double)(int8_t)fz_u8(f) + (double)fz_u8(f) / 256.0) / 16.0;
  switch (c % 16) {
  case 0: return NAN;
  case 1: return INFINITY;
  case 2: return -INFINITY;
  case 3: return 0.0;
  case 4: return -0.0;
  case 5: return 1e308;
  case 6: return -1e308;
  case 7: return DBL_MIN;
  case 8: return 4.9e-324; /* the smallest subnormal */
  case 9: return DBL_MAX;
  case 10: return 1e-300;
  case 11: return 1e150;
  case 12: return 1.0;
  default: {
    uint64_t bits = ((uint64_t)fz_u32(f) << 32) | fz_u32(f);
    double v;
    memcpy(&v, &bits, sizeof v);
    return v;
  }
  }
}

/* an rtol, mostly valid */
static inline double fz_rtol(fz *f) {
  uint8_t c = fz_u8(f);
  if (c < 200) return (c % 4 == 0) ? 0.0 : 1e-9;
  return fz_double(f);
}

/* exactly count doubles on the heap (count may be 0: a 1-byte block nobody may read), filled
 * from the input; *nonfinite set if any is NaN or Inf */
static inline double *fz_doubles(fz *f, size_t count, int *nonfinite) {
  size_t i;
  double *x = (double *)malloc(count ? count * sizeof(double) : 1);
  if (x == NULL) abort();
  for (i = 0; i < count; ++i) {
    x[i] = fz_double(f);
    if (nonfinite != NULL && !isfinite(x[i])) *nonfinite = 1;
  }
  return x;
}

/* an output block of exactly count doubles, poisoned with NaN so unwritten entries show */
static inline double *fz_out(size_t count) {
  size_t i;
  double *x = (double *)malloc(count ? count * sizeof(double) : 1);
  if (x == NULL) abort();
  for (i = 0; i < count; ++i) x[i] = NAN;
  return x;
}

/* a product of dimensions as a count, 0 if any is out of range (then nothing may be read) */
static inline size_t fz_count2(int a, int b) {
  if (!fz_dim_valid(a) || !fz_dim_valid(b)) return 0;
  return (size_t)a * (size_t)b;
}

/* the workspace length to claim: the exact need, a little short, 0, or a little more */
static inline size_t fz_nwork(fz *f, size_t need, int *short_ws) {
  uint8_t c = fz_u8(f);
  size_t n = need;
  if (c >= 200 && need > 0) n = need - 1 - (size_t)(fz_u8(f)) % need;
  else if (c >= 190) n = 0;
  else if (c >= 180) n = need + (size_t)(c % 5);
  *short_ws = n < need;
  return n;
}

#define FZ_FAIL(...)                                                                               \
  do {                                                                                             \
    fprintf(stderr, "fuzz: " __VA_ARGS__);                                                         \
    fprintf(stderr, "\n");                                                                         \
    abort();                                                                                       \
  } while (0)

static inline void fz_status_known(const char *fn, int st) {
  if (st > 0 || strcmp(drm_status_message(st), "unknown status") == 0)
    FZ_FAIL("%s returned %d, not a drm_status", fn, st);
}

/* a call that must fail (bad input) must not return DRM_OK */
static inline void fz_expect_error(const char *fn, int st, int bad, const char *why) {
  fz_status_known(fn, st);
  if (bad && st == DRM_OK) FZ_FAIL("%s returned DRM_OK on a bad input (%s)", fn, why);
}

static inline void fz_expect_finite(const char *fn, const char *what, size_t count, const double *x) {
  size_t i;
  for (i = 0; i < count; ++i)
    if (!isfinite(x[i])) FZ_FAIL("%s returned DRM_OK with %s[%zu] = %g", fn, what, i, x[i]);
}

#endif
