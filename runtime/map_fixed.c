/* map_fixed.c: drm_reconfiguration_map's measures at one configuration for one shape, nv = 4 with
 * two task rows on each point (the 4-link arm's x-y maps: bench_manipulator, the paper's figures),
 * in fixed-size code.
 *
 * Every step of the general path (measures.c: project_out, singular_values, noise_floor, drop_noise,
 * measure_of; linalg.c: drm__cholesky, drm__cholesky_solve, drm__jacobi, drm__norm2) is written out
 * with its sizes known: the same operations on the same doubles in the same order, so the same
 * results bit for bit, statuses included (runtime/tests/test_runtime.c, fuzz_measures and
 * tests/test_map.py compare the two paths for equality). What goes is what the sizes make
 * redundant: the loops' bounds and index arithmetic, the calls between the steps, the copies into
 * workspace, the pair loops of a two-column Jacobi sweep. The rare branches (squares out of range
 * in a norm, pivots outside [2^-500, 2^500]) call the general functions, which take them the same
 * way. Any change to those functions' arithmetic must be made here too: the tests fail otherwise. */
#include <float.h>
#include <math.h>

#include "drm.h"
#include "internal.h"

/* drm__norm2(4, x) */
static double norm4(const double *x) {
  double acc = 0.0;
  acc += x[0] * x[0];
  acc += x[1] * x[1];
  acc += x[2] * x[2];
  acc += x[3] * x[3];
  if (acc > 1e-290 && acc < 1e290) return sqrt(acc);
  return drm__norm2(4, x);
}

/* drm__norm2(8, x) */
static double norm8(const double *x) {
  double acc = 0.0;
  int i;
  for (i = 0; i < 8; ++i) acc += x[i] * x[i];
  if (acc > 1e-290 && acc < 1e290) return sqrt(acc);
  return drm__norm2(8, x);
}

/* the dot product of two 4-vectors, summed as the general loops sum it (from +0.0, ascending) */
static double dot4(const double *a, const double *b) {
  double d = 0.0;
  d += a[0] * b[0];
  d += a[1] * b[1];
  d += a[2] * b[2];
  d += a[3] * b[3];
  return d;
}

/* drm__jacobi(4, 2, g, NULL): one column pair, so a sweep is one rotation or the end */
static int jacobi42(double *g) {
  const double tol = 4.0 * DBL_EPSILON;
  double amax = 0.0, scale = 1.0;
  int i, e2, sweep, st = DRM_ERR_NO_CONVERGENCE;
  for (i = 0; i < 8; ++i)
    if (fabs(g[i]) > amax) amax = fabs(g[i]);
  if (amax > 0.0 && (amax < 0x1p-400 || amax > 0x1p400)) {
    (void)frexp(amax, &e2);
    scale = ldexp(1.0, -e2);
    for (i = 0; i < 8; ++i) g[i] *= scale;
  }
  for (sweep = 0; sweep < DRM__JACOBI_MAX_SWEEPS; ++sweep) {
    double alpha = 0.0, beta = 0.0, gamma = 0.0, zeta, t, cs, sn;
    for (i = 0; i < 4; ++i) {
      alpha += g[i] * g[i];
      beta += g[4 + i] * g[4 + i];
      gamma += g[i] * g[4 + i];
    }
    if (alpha == 0.0 || beta == 0.0 || fabs(gamma) <= tol * sqrt(alpha) * sqrt(beta)) {
      st = DRM_OK;
      break;
    }
    zeta = (beta - alpha) / (2.0 * gamma);
    t = fabs(zeta) > 1e150 ? 0.5 / zeta : (zeta >= 0.0 ? 1.0 : -1.0) / (fabs(zeta) + sqrt(1.0 + zeta * zeta));
    cs = 1.0 / sqrt(1.0 + t * t);
    sn = cs * t;
    for (i = 0; i < 4; ++i) {
      double a = g[i], b = g[4 + i];
      g[i] = cs * a - sn * b;
      g[4 + i] = sn * a + cs * b;
    }
  }
  if (scale != 1.0)
    for (i = 0; i < 8; ++i) g[i] /= scale;
  return st;
}

/* project_out(4, 2, 2, Y, X, rtol, T, NULL): T = X - Q Q^T X, Q a basis of Y's numerical column
 * space (Y destroyed), with the general path's re-orthogonalisation and rank rule */
static int project_out42(double *Y, const double *X, double rtol, double *T) {
  double n0, n1, smax = 0.0, q[8];
  int i, j, r = 0, st;
  if ((st = jacobi42(Y)) != DRM_OK) return st;
  n0 = norm4(Y);
  n1 = norm4(Y + 4);
  if (n0 > smax) smax = n0;
  if (n1 > smax) smax = n1;
  /* column 0 has nothing kept before it: its norm is n0 again */
  if (n0 > 0.0 && n0 > rtol * smax) {
    for (i = 0; i < 4; ++i) q[i] = Y[i] / n0;
    r = 1;
  }
  if (r == 1) {
    double d = dot4(q, Y + 4);
    for (i = 0; i < 4; ++i) Y[4 + i] -= d * q[i];
    n1 = norm4(Y + 4);
  }
  if (n1 > 0.0 && n1 > rtol * smax) {
    for (i = 0; i < 4; ++i) q[4 * r + i] = Y[4 + i] / n1;
    ++r;
  }
  for (j = 0; j < 2; ++j) {
    const double *x = X + 4 * j;
    double *t = T + 4 * j;
    for (i = 0; i < 4; ++i) t[i] = x[i];
    if (r >= 1) {
      double d = dot4(q, x);
      for (i = 0; i < 4; ++i) t[i] -= d * q[i];
    }
    if (r == 2) {
      double d = dot4(q + 4, x);
      for (i = 0; i < 4; ++i) t[i] -= d * q[4 + i];
    }
  }
  return DRM_OK;
}

/* singular_values(4, 2, T, s, G): descending */
static int singular_values42(const double *T, double *s) {
  double g[8], a, b;
  int i, st;
  for (i = 0; i < 8; ++i) g[i] = T[i];
  if ((st = jacobi42(g)) != DRM_OK) return st;
  a = norm4(g);
  b = norm4(g + 4);
  /* the selection sort moves the second only when strictly larger */
  s[0] = b > a ? b : a;
  s[1] = b > a ? a : b;
  return DRM_OK;
}

/* drop_noise(2, s, floor) then measure_of(2, s, rtol, rank) */
static double measure42(double *s, double floor, double rtol, int *rank) {
  int r = 0, i;
  double w = 1.0;
  for (i = 0; i < 2; ++i)
    if (s[i] <= floor) s[i] = 0.0;
  if (s[0] > 0.0)
    while (r < 2 && s[r] > rtol * s[0]) ++r;
  for (i = 0; i < r; ++i) w *= s[i];
  *rank = r;
  return r == 0 ? 0.0 : w;
}

/* drm__cholesky(4, M, L): the lower triangle of L (4 x 4, column-major); the upper is not read */
static int cholesky4(const double *M, double *L) {
  const double lim = 64.0 * DBL_EPSILON;
  double d;
  d = M[0];
  if (!(d > lim * fabs(M[0])) || !isfinite(d)) return DRM_ERR_NOT_SPD;
  d = sqrt(d);
  L[0] = d;
  L[1] = M[1] / d;
  L[2] = M[2] / d;
  L[3] = M[3] / d;
  d = M[5];
  d -= L[1] * L[1];
  if (!(d > lim * fabs(M[5])) || !isfinite(d)) return DRM_ERR_NOT_SPD;
  d = sqrt(d);
  L[5] = d;
  L[6] = (M[6] - L[2] * L[1]) / d;
  L[7] = (M[7] - L[3] * L[1]) / d;
  d = M[10];
  d -= L[2] * L[2];
  d -= L[6] * L[6];
  if (!(d > lim * fabs(M[10])) || !isfinite(d)) return DRM_ERR_NOT_SPD;
  d = sqrt(d);
  L[10] = d;
  L[11] = ((M[11] - L[3] * L[2]) - L[7] * L[6]) / d;
  d = M[15];
  d -= L[3] * L[3];
  d -= L[7] * L[7];
  d -= L[11] * L[11];
  if (!(d > lim * fabs(M[15])) || !isfinite(d)) return DRM_ERR_NOT_SPD;
  L[15] = sqrt(d);
  return DRM_OK;
}

/* drm__cholesky_solve(4, L, 2, B) on B (4 x 2) */
static int cholesky_solve42(const double *L, double *B) {
  double i0, i1, i2, i3;
  int c, i;
  for (i = 0; i < 4; ++i) {
    double d = L[5 * i];
    /* the general function's division path */
    if (!(fabs(d) >= 0x1p-500 && fabs(d) <= 0x1p500)) return drm__cholesky_solve(4, L, 2, B);
  }
  i0 = 1.0 / L[0];
  i1 = 1.0 / L[5];
  i2 = 1.0 / L[10];
  i3 = 1.0 / L[15];
  for (c = 0; c < 2; ++c) {
    double *b = B + 4 * c, b0, b1, b2, b3;
    b0 = b[0] * i0;
    b1 = (b[1] - L[1] * b0) * i1;
    b2 = ((b[2] - L[2] * b0) - L[6] * b1) * i2;
    b3 = (((b[3] - L[3] * b0) - L[7] * b1) - L[11] * b2) * i3;
    b3 = b3 * i3;
    b2 = (b2 - L[11] * b3) * i2;
    b1 = ((b1 - L[6] * b2) - L[7] * b3) * i1;
    b0 = (((b0 - L[1] * b1) - L[2] * b2) - L[3] * b3) * i0;
    b[0] = b0, b[1] = b1, b[2] = b2, b[3] = b3;
  }
  /* a sum of finite doubles that is finite proves them finite (drm__all_finite's test) */
  {
    double s = 0.0;
    for (i = 0; i < 8; ++i) s += B[i];
    if (s - s == 0.0) return DRM_OK;
  }
  return drm__all_finite(8, B) ? DRM_OK : DRM_ERR_OVERFLOW;
}

int drm__map_point_fixed(const double *M, const double *JjT, const double *JnT, double rtol, double *rmm,
                         int *rank_rme, double *sv_rme, double *drmm, int *rank_drm, double *sv_drm) {
  double Y[8], T[8], L[16], Xj[8], Xn[8], s[2];
  int i, r, st;
  /* RME: R^T = Jj^T - W W^T Jj^T */
  for (i = 0; i < 8; ++i) Y[i] = JnT[i];
  if ((st = project_out42(Y, JjT, rtol, T)) != DRM_OK) return st;
  if ((st = singular_values42(T, s)) != DRM_OK) return st;
  *rmm = measure42(s, 6.0 * DBL_EPSILON * norm8(JjT), rtol, &r);
  if (rank_rme != NULL) *rank_rme = r;
  if (sv_rme != NULL) sv_rme[0] = s[0], sv_rme[1] = s[1];
  /* DRM: A^T = (I - B+ B) M^-1 Jj^T */
  if ((st = cholesky4(M, L)) != DRM_OK) return st;
  for (i = 0; i < 8; ++i) Xj[i] = JjT[i], Xn[i] = JnT[i];
  if ((st = cholesky_solve42(L, Xj)) != DRM_OK) return st;
  if ((st = cholesky_solve42(L, Xn)) != DRM_OK) return st;
  if ((st = project_out42(Xn, Xj, rtol, T)) != DRM_OK) return st;
  if ((st = singular_values42(T, s)) != DRM_OK) return st;
  *drmm = measure42(s, 6.0 * DBL_EPSILON * norm8(Xj), rtol, &r);
  if (rank_drm != NULL) *rank_drm = r;
  if (sv_drm != NULL) sv_drm[0] = s[0], sv_drm[1] = s[1];
  return DRM_OK;
}
