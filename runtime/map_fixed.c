/* map_fixed.c: drm_reconfiguration_map for one shape, nv = 4 with two task rows on each point and
 * the combined mass_jacobians kernel (the 4-link arm's x-y maps: bench_manipulator, the paper's
 * figures), in fixed-size code.
 *
 * Every step of the general path (measures.c: project_out, singular_values, noise_floor, drop_noise,
 * measure_of; linalg.c: drm__cholesky, drm__cholesky_solve, drm__jacobi, drm__norm2) is written out
 * with its sizes known: the same operations on the same doubles in the same order, so the same
 * results bit for bit, statuses and the outputs written before a failure included
 * (runtime/tests/test_map_fixed.c, fuzz_measures and tests/core/test_model.py compare the two paths for
 * equality). Three places reach the same doubles by a shorter way, each said where it is: the
 * order of the largest-entry scan, the reciprocals the two solves share, the norms taken from a
 * Jacobi's last sums of squares. What goes is what the sizes make redundant: the loops' bounds and
 * index arithmetic, the calls and copies between the steps, the pair loops of a two-column Jacobi
 * sweep. The rare branches (squares out of range in a norm, pivots outside [2^-500, 2^500]) call the
 * general functions. Any change to those functions' arithmetic must be made here too: the tests
 * fail otherwise.
 *
 * The loop (drm__map_fixed) takes DRM__MAP_LANES configurations a round and runs each stage's
 * Jacobi SVDs side by side: every rotation chains square roots and divisions, and independent
 * chains overlap in the processor (bench-map, bench-sweep: docs/measurements.md). The loop then
 * retires several instructions a cycle, so what is left to take is instructions: with SSE2, a
 * pair of configurations whose every step takes its common branch runs packed, one configuration
 * in each half of a register (lanes_run2), and any other pair takes the scalar steps; the kernel
 * is called without the per-call work a general call repeats (kernel_mj). */
#include <float.h>
#include <math.h>

#include "map.h"
#include "status.h"
#include "internal.h"
#include "tree.h"

#if DRM__MAP_SSE2
#include <emmintrin.h>
#endif

/* drm__norm2(4, x): the general loop's sum from +0.0, whose first add is exact (a square is
 * never -0) */
static double norm4(const double *x) {
  double acc = x[0] * x[0] + x[1] * x[1] + x[2] * x[2] + x[3] * x[3];
  if (acc > 1e-290 && acc < 1e290) return sqrt(acc);
  return drm__norm2(4, x);
}

/* the same, given the sum of squares when a Jacobi's last sweep computed it (sum >= 0: the same
 * expression on the same doubles), else -1 */
static double norm4_of(double sum, const double *x) {
  if (sum > 1e-290 && sum < 1e290) return sqrt(sum);
  return sum < 0.0 ? norm4(x) : drm__norm2(4, x);
}

/* drm__norm2(8, x) */
static double norm8(const double *x) {
  double acc = x[0] * x[0] + x[1] * x[1] + x[2] * x[2] + x[3] * x[3] + x[4] * x[4] + x[5] * x[5] + x[6] * x[6] +
               x[7] * x[7];
  if (acc > 1e-290 && acc < 1e290) return sqrt(acc);
  return drm__norm2(8, x);
}

/* the dot product of two 4-vectors, summed as the general loops sum it (from +0.0, ascending) */
static double dot4(const double *a, const double *b) {
  return 0.0 + a[0] * b[0] + a[1] * b[1] + a[2] * b[2] + a[3] * b[3];
}

/* the larger of two finite doubles, as drm__jacobi's scan keeps it */
static double max2(double a, double b) { return b > a ? b : a; }

/* drm__jacobi(4, 2, g, NULL) in three parts, so that independent matrices can be rotated side by
 * side (their dependency chains of square roots and divisions then overlap in the processor
 * instead of waiting on each other): jac_begin scales, jac_sweep makes one sweep (one column pair:
 * one rotation, or the finding that there is none to make, returned as 1), jac_end unscales, all
 * in place in g. The scan for the largest entry takes the maxima in another order: the same value
 * for the finite entries the map feeds it (the kernel's checked outputs, finite solves, their
 * projections). Returns the scale (1 where none was needed). */
static double jac_begin(double *g) {
  double amax, sc;
  int e2, i;
  amax = max2(max2(max2(fabs(g[0]), fabs(g[1])), max2(fabs(g[2]), fabs(g[3]))),
              max2(max2(fabs(g[4]), fabs(g[5])), max2(fabs(g[6]), fabs(g[7]))));
  if (!(amax > 0.0 && (amax < 0x1p-400 || amax > 0x1p400))) return 1.0;
  (void)frexp(amax, &e2);
  sc = ldexp(1.0, -e2);
  for (i = 0; i < 8; ++i) g[i] *= sc;
  return sc;
}

/* one sweep; ab: the columns' sums of squares as it found them */
static int jac_sweep(double *g, double *ab) {
  const double tol = 4.0 * DBL_EPSILON;
  double a0 = g[0], a1 = g[1], a2 = g[2], a3 = g[3], b0 = g[4], b1 = g[5], b2 = g[6], b3 = g[7];
  double alpha = a0 * a0 + a1 * a1 + a2 * a2 + a3 * a3, beta = b0 * b0 + b1 * b1 + b2 * b2 + b3 * b3;
  double gamma = 0.0 + a0 * b0 + a1 * b1 + a2 * b2 + a3 * b3, zeta, t, cs, sn;
  ab[0] = alpha, ab[1] = beta;
  if (alpha == 0.0 || beta == 0.0 || fabs(gamma) <= tol * sqrt(alpha) * sqrt(beta)) return 1;
  zeta = (beta - alpha) / (2.0 * gamma);
  t = fabs(zeta) > 1e150 ? 0.5 / zeta : (zeta >= 0.0 ? 1.0 : -1.0) / (fabs(zeta) + sqrt(1.0 + zeta * zeta));
  cs = 1.0 / sqrt(1.0 + t * t);
  sn = cs * t;
  g[0] = cs * a0 - sn * b0, g[4] = sn * a0 + cs * b0;
  g[1] = cs * a1 - sn * b1, g[5] = sn * a1 + cs * b1;
  g[2] = cs * a2 - sn * b2, g[6] = sn * a2 + cs * b2;
  g[3] = cs * a3 - sn * b3, g[7] = sn * a3 + cs * b3;
  return 0;
}

static void jac_end(double sc, double *g) {
  int i;
  if (sc != 1.0)
    for (i = 0; i < 8; ++i) g[i] /= sc;
}

/* drm__jacobi(4, 2, ., NULL) on count (<= 2 DRM__MAP_LANES) independent matrices g[i] side by
 * side: each gets exactly the sweeps it would get alone, and its own status st[i]; sums[2 i],
 * sums[2 i + 1]: its columns' sums of squares as its last sweep found them (the columns it
 * returns) where it was not scaled, else -1 */
static void jacobi42_many(int count, double *const *g, int *st, double *sums) {
  double sc[2 * DRM__MAP_LANES];
  int done[2 * DRM__MAP_LANES], i, left = count, sweep;
  for (i = 0; i < count; ++i) sc[i] = jac_begin(g[i]), done[i] = 0;
  for (sweep = 0; sweep < DRM__JACOBI_MAX_SWEEPS && left > 0; ++sweep)
    for (i = 0; i < count; ++i)
      if (!done[i] && jac_sweep(g[i], sums + 2 * i)) done[i] = 1, --left;
  for (i = 0; i < count; ++i) {
    st[i] = done[i] ? DRM_OK : DRM_ERR_NO_CONVERGENCE;
    if (sc[i] != 1.0) sums[2 * i] = sums[2 * i + 1] = -1.0;
    jac_end(sc[i], g[i]);
  }
}

/* project_out(4, 2, 2, Y, X, rtol, T, NULL) after its Jacobi on Y: T = X - Q Q^T X, Q a basis of
 * Y's numerical column space (Y destroyed), with the general path's re-orthogonalisation and
 * rank rule */
static void project_rest42(double *Y, const double *X, double rtol, double *T, const double *sums) {
  double n0, n1, smax = 0.0, q[8];
  int r = 0;
  n0 = norm4_of(sums[0], Y);
  n1 = norm4_of(sums[1], Y + 4);
  if (n0 > smax) smax = n0;
  if (n1 > smax) smax = n1;
  /* column 0 has nothing kept before it: its norm is n0 again */
  if (n0 > 0.0 && n0 > rtol * smax) {
    double d;
    q[0] = Y[0] / n0, q[1] = Y[1] / n0, q[2] = Y[2] / n0, q[3] = Y[3] / n0;
    r = 1;
    d = dot4(q, Y + 4);
    Y[4] -= d * q[0], Y[5] -= d * q[1], Y[6] -= d * q[2], Y[7] -= d * q[3];
    n1 = norm4(Y + 4);
  }
  if (n1 > 0.0 && n1 > rtol * smax) {
    double *qr = q + 4 * r;
    qr[0] = Y[4] / n1, qr[1] = Y[5] / n1, qr[2] = Y[6] / n1, qr[3] = Y[7] / n1;
    ++r;
  }
  T[0] = X[0], T[1] = X[1], T[2] = X[2], T[3] = X[3], T[4] = X[4], T[5] = X[5], T[6] = X[6], T[7] = X[7];
  if (r >= 1) {
    double d0 = dot4(q, X), d1 = dot4(q, X + 4);
    T[0] -= d0 * q[0], T[1] -= d0 * q[1], T[2] -= d0 * q[2], T[3] -= d0 * q[3];
    T[4] -= d1 * q[0], T[5] -= d1 * q[1], T[6] -= d1 * q[2], T[7] -= d1 * q[3];
  }
  if (r == 2) {
    double d0 = dot4(q + 4, X), d1 = dot4(q + 4, X + 4);
    T[0] -= d0 * q[4], T[1] -= d0 * q[5], T[2] -= d0 * q[6], T[3] -= d0 * q[7];
    T[4] -= d1 * q[4], T[5] -= d1 * q[5], T[6] -= d1 * q[6], T[7] -= d1 * q[7];
  }
}

/* singular_values(4, 2, T, s, G) after its Jacobi on T: the column norms, descending */
static void singular_rest42(const double *T, double *s, const double *sums) {
  double a = norm4_of(sums[0], T), b = norm4_of(sums[1], T + 4);
  /* the selection sort moves the second only when strictly larger */
  s[0] = b > a ? b : a;
  s[1] = b > a ? a : b;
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

/* drm__cholesky_solve(4, L, 2, .) on Bj (4 x 2), then on Bn (4 x 2): the same reciprocals for
 * both (the general function computes them again, to the same doubles), the status of the
 * first that fails */
static int cholesky_solve42_two(const double *L, double *Bj, double *Bn) {
  double i0, i1, i2, i3, *B[2];
  int c, i, st;
  B[0] = Bj, B[1] = Bn;
  for (i = 0; i < 4; ++i) {
    double d = L[5 * i];
    /* the general function's division path */
    if (!(fabs(d) >= 0x1p-500 && fabs(d) <= 0x1p500)) {
      if ((st = drm__cholesky_solve(4, L, 2, Bj)) != DRM_OK) return st;
      return drm__cholesky_solve(4, L, 2, Bn);
    }
  }
  i0 = 1.0 / L[0];
  i1 = 1.0 / L[5];
  i2 = 1.0 / L[10];
  i3 = 1.0 / L[15];
  for (c = 0; c < 4; ++c) {
    double *b = B[c / 2] + 4 * (c % 2), b0, b1, b2, b3;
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
  /* each block finite, as drm__all_finite decides it: a finite sum proves its terms finite */
  for (c = 0; c < 2; ++c) {
    const double *x = B[c];
    double sum = x[0] + x[1] + x[2] + x[3] + x[4] + x[5] + x[6] + x[7];
    if (!(sum - sum == 0.0) && !drm__all_finite(8, x)) return DRM_ERR_OVERFLOW;
  }
  return DRM_OK;
}

/* one configuration's problem and results: the general path's steps, RME then DRM,
 *   RME: Jacobi on Jn^T, project Jj^T, Jacobi on that, its norms;
 *   DRM: Cholesky, two solves, Jacobi on M^-1 Jn^T, project M^-1 Jj^T, Jacobi on that, norms;
 * run for up to DRM__MAP_LANES configurations at a time with every Jacobi of a stage side by side (the RME's
 * first beside the DRM's, and beside the other configuration's): a configuration's time is the
 * latency of its square roots and divisions (each rotation chains three of each), and
 * independent chains overlap in the processor where one chain would wait */
typedef struct {
  const double *M, *JjT, *JnT;
  double Y[8], Tr[8], Td[8], L[16], Xj[8], Xn[8], sr[2], sd[2], rmm, drmm;
  int st_r, st_d, rank_rme, rank_drm;
} lane;

static void lanes_run(int nl, lane *ln, double rtol) {
  /* initialised for gcc -O1 -fsanitize=address, which cannot see that c entries are set */
  double *g[2 * DRM__MAP_LANES] = {NULL}, sums[4 * DRM__MAP_LANES] = {0.0};
  int st[2 * DRM__MAP_LANES] = {0}, l, i, c;
  for (l = 0; l < nl; ++l) {
    lane *x = &ln[l];
    for (i = 0; i < 8; ++i) x->Y[i] = x->JnT[i], x->Xj[i] = x->JjT[i], x->Xn[i] = x->JnT[i];
    x->st_r = DRM_OK;
    x->st_d = cholesky4(x->M, x->L);
    if (x->st_d == DRM_OK) x->st_d = cholesky_solve42_two(x->L, x->Xj, x->Xn);
  }
  /* the first Jacobis: Jn^T's, and M^-1 Jn^T's where the DRM got that far */
  for (l = c = 0; l < nl; ++l) {
    g[c++] = ln[l].Y;
    if (ln[l].st_d == DRM_OK) g[c++] = ln[l].Xn;
  }
  jacobi42_many(c, g, st, sums);
  for (l = c = 0; l < nl; ++l) {
    lane *x = &ln[l];
    int cr = c++, cd = c;
    x->st_r = st[cr];
    if (x->st_d == DRM_OK) x->st_d = st[c++];
    if (x->st_r == DRM_OK) project_rest42(x->Y, x->JjT, rtol, x->Tr, sums + 2 * cr);
    if (x->st_r == DRM_OK && x->st_d == DRM_OK) project_rest42(x->Xn, x->Xj, rtol, x->Td, sums + 2 * cd);
  }
  /* the second: the projections' */
  for (l = c = 0; l < nl; ++l) {
    if (ln[l].st_r != DRM_OK) continue;
    g[c++] = ln[l].Tr;
    if (ln[l].st_d == DRM_OK) g[c++] = ln[l].Td;
  }
  jacobi42_many(c, g, st, sums);
  for (l = c = 0; l < nl; ++l) {
    lane *x = &ln[l];
    int cr, cd;
    if (x->st_r != DRM_OK) continue;
    cr = c++, cd = c;
    x->st_r = st[cr];
    if (x->st_d == DRM_OK) x->st_d = st[c++];
    if (x->st_r != DRM_OK) continue;
    singular_rest42(x->Tr, x->sr, sums + 2 * cr);
    x->rmm = measure42(x->sr, 6.0 * DBL_EPSILON * norm8(x->JjT), rtol, &x->rank_rme);
    if (x->st_d != DRM_OK) continue;
    singular_rest42(x->Td, x->sd, sums + 2 * cd);
    x->drmm = measure42(x->sd, 6.0 * DBL_EPSILON * norm8(x->Xj), rtol, &x->rank_drm);
  }
}

#if DRM__MAP_SSE2
/* lanes_run(2, ln, rtol) in the common case, the two configurations packed into the halves of
 * SSE2 registers: each half does the scalar steps' operations on its own doubles, in their order
 * (IEEE add, subtract, multiply, divide and square root round the same packed or not), so each
 * half's results are the scalar path's bit for bit. The common case is where every step takes
 * its usual branch in both: the Cholesky pivots accepted and inside the solves' range, finite
 * solves, no Jacobi needing its scaling, every Jacobi converged, both projections of full rank,
 * every sum of squares inside the norms' range. Anything else, in either half, returns 0 with
 * nothing written, and the caller runs the scalar steps for the pair. The time this saves is
 * instructions: the scalar map already retires several a cycle. */
typedef __m128d v2;

static v2 v2set(double lo, double hi) { return _mm_set_pd(hi, lo); }
static v2 v2c(double x) { return _mm_set1_pd(x); }
static v2 v2abs(v2 x) { return _mm_andnot_pd(_mm_set1_pd(-0.0), x); }
/* m ? x : y in each half (m: all ones or all zeros in each) */
static v2 v2sel(v2 m, v2 x, v2 y) { return _mm_or_pd(_mm_and_pd(m, x), _mm_andnot_pd(m, y)); }
/* both halves true */
static int v2all(v2 m) { return _mm_movemask_pd(m) == 3; }
/* inside (lo, hi), exclusive, in both halves */
static int v2inside(v2 x, double lo, double hi) {
  return v2all(_mm_and_pd(_mm_cmpgt_pd(x, v2c(lo)), _mm_cmplt_pd(x, v2c(hi))));
}
static v2 v2sum4sq(const v2 *x) { return x[0] * x[0] + x[1] * x[1] + x[2] * x[2] + x[3] * x[3]; }
static v2 v2dot4(const v2 *a, const v2 *b) { return v2c(0.0) + a[0] * b[0] + a[1] * b[1] + a[2] * b[2] + a[3] * b[3]; }

/* a 4 x 2 matrix of each configuration, columns a and b (jac_sweep's names) */
typedef struct {
  v2 a[4], b[4];
} m42;

static void m42_load(m42 *x, const double *g0, const double *g1) {
  int i;
  for (i = 0; i < 4; ++i) x->a[i] = v2set(g0[i], g1[i]), x->b[i] = v2set(g0[4 + i], g1[4 + i]);
}

/* jac_begin's test that no scaling is needed, in both halves */
static int m42_unscaled(const m42 *x) {
  v2 amax = v2abs(x->a[0]);
  int i;
  for (i = 1; i < 4; ++i) amax = _mm_max_pd(amax, v2abs(x->a[i]));
  for (i = 0; i < 4; ++i) amax = _mm_max_pd(amax, v2abs(x->b[i]));
  /* scaled where amax > 0 and outside [2^-400, 2^400]: unscaled where amax == 0 or inside */
  return v2all(_mm_or_pd(_mm_cmpeq_pd(amax, v2c(0.0)),
                         _mm_and_pd(_mm_cmpge_pd(amax, v2c(0x1p-400)), _mm_cmple_pd(amax, v2c(0x1p400)))));
}

/* jac_sweep in both halves: the halves that found nothing to rotate (bit i: half i) keep their
 * columns (and would find nothing again on the same doubles, so a half that is done stays done
 * while the other rotates on); ab[0], ab[1]: the sums of squares it found */
static int m42_sweep(m42 *j, v2 *ab) {
  const v2 one = v2c(1.0), zero = v2c(0.0);
  v2 alpha = v2sum4sq(j->a), beta = v2sum4sq(j->b), gamma = v2dot4(j->a, j->b), conv, zeta, az, big, t, cs, sn;
  int i, bits;
  ab[0] = alpha, ab[1] = beta;
  conv = _mm_or_pd(_mm_or_pd(_mm_cmpeq_pd(alpha, zero), _mm_cmpeq_pd(beta, zero)),
                   _mm_cmple_pd(v2abs(gamma), v2c(4.0 * DBL_EPSILON) * _mm_sqrt_pd(alpha) * _mm_sqrt_pd(beta)));
  bits = _mm_movemask_pd(conv);
  if (bits == 3) return 3;
  /* a finished half divides by 1, not its gamma (perhaps 0): its results are not kept */
  zeta = (beta - alpha) / (v2c(2.0) * v2sel(conv, one, gamma));
  az = v2abs(zeta);
  big = _mm_cmpgt_pd(az, v2c(1e150));
  /* jac_sweep's two ways to t, as one division: 0.5 / zeta or sign(zeta) / (|zeta| + sqrt(1 + zeta^2)) */
  t = v2sel(big, v2c(0.5), v2sel(_mm_cmpge_pd(zeta, zero), one, v2c(-1.0))) /
      v2sel(big, zeta, az + _mm_sqrt_pd(one + zeta * zeta));
  cs = one / _mm_sqrt_pd(one + t * t);
  sn = cs * t;
  for (i = 0; i < 4; ++i) {
    v2 a = j->a[i], b = j->b[i];
    j->a[i] = cs * a - sn * b, j->b[i] = sn * a + cs * b;
    if (bits != 0) j->a[i] = v2sel(conv, a, j->a[i]), j->b[i] = v2sel(conv, b, j->b[i]);
  }
  return bits;
}

/* two packed Jacobis side by side (jacobi42_many's overlap): 1 when all four converged */
static int m42_jacobi2(m42 *x, m42 *y, v2 *abx, v2 *aby) {
  int sweep, dx = 0, dy = 0;
  for (sweep = 0; sweep < DRM__JACOBI_MAX_SWEEPS && (dx != 3 || dy != 3); ++sweep) {
    if (dx != 3) dx = m42_sweep(x, abx);
    if (dy != 3) dy = m42_sweep(y, aby);
  }
  return dx == 3 && dy == 3;
}

/* norm4_of(sum, .) where the sums lie inside its range; 0 otherwise */
static int v2norm_of(v2 sum, v2 *n) {
  if (!v2inside(sum, 1e-290, 1e290)) return 0;
  *n = _mm_sqrt_pd(sum);
  return 1;
}

/* project_rest42 where the rank is 2 in both halves: T = X - q0 q0^T X - q1 q1^T X */
static int m42_project(m42 *Y, const m42 *X, double rtol, m42 *T, const v2 *sums) {
  v2 n0, n1, smax, lim, d, d0, d1, q0[4], q1[4];
  int i;
  if (!v2norm_of(sums[0], &n0) || !v2norm_of(sums[1], &n1)) return 0;
  smax = _mm_max_pd(n0, n1);
  lim = v2c(rtol) * smax;
  if (!v2all(_mm_and_pd(_mm_cmpgt_pd(n0, v2c(0.0)), _mm_cmpgt_pd(n0, lim)))) return 0;
  for (i = 0; i < 4; ++i) q0[i] = Y->a[i] / n0;
  d = v2dot4(q0, Y->b);
  for (i = 0; i < 4; ++i) Y->b[i] = Y->b[i] - d * q0[i];
  if (!v2norm_of(v2sum4sq(Y->b), &n1)) return 0;
  if (!v2all(_mm_and_pd(_mm_cmpgt_pd(n1, v2c(0.0)), _mm_cmpgt_pd(n1, lim)))) return 0;
  for (i = 0; i < 4; ++i) q1[i] = Y->b[i] / n1;
  d0 = v2dot4(q0, X->a), d1 = v2dot4(q0, X->b);
  for (i = 0; i < 4; ++i) T->a[i] = X->a[i] - d0 * q0[i], T->b[i] = X->b[i] - d1 * q0[i];
  d0 = v2dot4(q1, X->a), d1 = v2dot4(q1, X->b);
  for (i = 0; i < 4; ++i) T->a[i] = T->a[i] - d0 * q1[i], T->b[i] = T->b[i] - d1 * q1[i];
  return 1;
}

/* cholesky4's pivot test, accepted in both halves */
static int v2pivot_ok(v2 d, v2 Mjj) {
  return v2all(_mm_and_pd(_mm_cmpgt_pd(d, v2c(64.0 * DBL_EPSILON) * v2abs(Mjj)), _mm_cmpeq_pd(d - d, v2c(0.0))));
}

/* norm8 of the matrix's entries where its sum of squares lies in range; 0 otherwise */
static int m42_norm8(const m42 *x, v2 *n) {
  v2 acc = x->a[0] * x->a[0] + x->a[1] * x->a[1] + x->a[2] * x->a[2] + x->a[3] * x->a[3] + x->b[0] * x->b[0] +
           x->b[1] * x->b[1] + x->b[2] * x->b[2] + x->b[3] * x->b[3];
  return v2norm_of(acc, n);
}

/* singular_rest42 where both sums of squares lie in the norms' range: the column norms, descending */
static int v2singular(const v2 *ab, v2 *s) {
  v2 a, b, d;
  if (!v2norm_of(ab[0], &a) || !v2norm_of(ab[1], &b)) return 0;
  d = _mm_cmpgt_pd(b, a);
  s[0] = v2sel(d, b, a), s[1] = v2sel(d, a, b);
  return 1;
}

static double v2lo(v2 x) { return _mm_cvtsd_f64(x); }
static double v2hi(v2 x) { return _mm_cvtsd_f64(_mm_unpackhi_pd(x, x)); }

static int lanes_run2(lane *ln, double rtol) {
  const double *M0 = ln[0].M, *M1 = ln[1].M;
  m42 Jj, Jn, Y, Xj, Xn, Tr, Td;
  v2 L[16], d, inv[4], abY[2], abX[2], abr[2], abd[2], a, b, sr[2], sd[2], nJ, nX;
  int i, c;
  m42_load(&Jj, ln[0].JjT, ln[1].JjT);
  m42_load(&Jn, ln[0].JnT, ln[1].JnT);
  /* cholesky4 */
#define MM(i) v2set(M0[i], M1[i])
  d = MM(0);
  if (!v2pivot_ok(d, MM(0))) return 0;
  d = _mm_sqrt_pd(d);
  L[0] = d, L[1] = MM(1) / d, L[2] = MM(2) / d, L[3] = MM(3) / d;
  d = MM(5);
  d = d - L[1] * L[1];
  if (!v2pivot_ok(d, MM(5))) return 0;
  d = _mm_sqrt_pd(d);
  L[5] = d, L[6] = (MM(6) - L[2] * L[1]) / d, L[7] = (MM(7) - L[3] * L[1]) / d;
  d = MM(10);
  d = d - L[2] * L[2];
  d = d - L[6] * L[6];
  if (!v2pivot_ok(d, MM(10))) return 0;
  d = _mm_sqrt_pd(d);
  L[10] = d, L[11] = ((MM(11) - L[3] * L[2]) - L[7] * L[6]) / d;
  d = MM(15);
  d = d - L[3] * L[3];
  d = d - L[7] * L[7];
  d = d - L[11] * L[11];
  if (!v2pivot_ok(d, MM(15))) return 0;
  L[15] = _mm_sqrt_pd(d);
#undef MM
  /* cholesky_solve42_two: pivots inside the division range, then the four columns */
  for (i = 0; i < 4; ++i) {
    v2 p = v2abs(L[5 * i]);
    if (!v2all(_mm_and_pd(_mm_cmpge_pd(p, v2c(0x1p-500)), _mm_cmple_pd(p, v2c(0x1p500))))) return 0;
    inv[i] = v2c(1.0) / L[5 * i];
  }
  Xj = Jj, Xn = Jn;
  for (c = 0; c < 4; ++c) {
    v2 *bb = c == 0 ? Xj.a : c == 1 ? Xj.b : c == 2 ? Xn.a : Xn.b, b0, b1, b2, b3;
    b0 = bb[0] * inv[0];
    b1 = (bb[1] - L[1] * b0) * inv[1];
    b2 = ((bb[2] - L[2] * b0) - L[6] * b1) * inv[2];
    b3 = (((bb[3] - L[3] * b0) - L[7] * b1) - L[11] * b2) * inv[3];
    b3 = b3 * inv[3];
    b2 = (b2 - L[11] * b3) * inv[2];
    b1 = ((b1 - L[6] * b2) - L[7] * b3) * inv[1];
    b0 = (((b0 - L[1] * b1) - L[2] * b2) - L[3] * b3) * inv[0];
    bb[0] = b0, bb[1] = b1, bb[2] = b2, bb[3] = b3;
  }
  /* each block finite as the scalar path's sum decides it (a sum that is not finite: scalar) */
  a = Xj.a[0] + Xj.a[1] + Xj.a[2] + Xj.a[3] + Xj.b[0] + Xj.b[1] + Xj.b[2] + Xj.b[3];
  b = Xn.a[0] + Xn.a[1] + Xn.a[2] + Xn.a[3] + Xn.b[0] + Xn.b[1] + Xn.b[2] + Xn.b[3];
  if (!v2all(_mm_and_pd(_mm_cmpeq_pd(a - a, v2c(0.0)), _mm_cmpeq_pd(b - b, v2c(0.0))))) return 0;
  /* the first Jacobis (Jn^T's, M^-1 Jn^T's), the projections, the second */
  Y = Jn;
  if (!m42_unscaled(&Y) || !m42_unscaled(&Xn) || !m42_jacobi2(&Y, &Xn, abY, abX)) return 0;
  if (!m42_project(&Y, &Jj, rtol, &Tr, abY) || !m42_project(&Xn, &Xj, rtol, &Td, abX)) return 0;
  if (!m42_unscaled(&Tr) || !m42_unscaled(&Td) || !m42_jacobi2(&Tr, &Td, abr, abd)) return 0;
  /* singular_rest42 */
  if (!v2singular(abr, sr) || !v2singular(abd, sd)) return 0;
  /* the noise floors: norm8 of Jj^T and of M^-1 Jj^T */
  if (!m42_norm8(&Jj, &nJ) || !m42_norm8(&Xj, &nX)) return 0;
  /* measure42 in each configuration */
  ln[0].sr[0] = v2lo(sr[0]), ln[0].sr[1] = v2lo(sr[1]), ln[1].sr[0] = v2hi(sr[0]), ln[1].sr[1] = v2hi(sr[1]);
  ln[0].sd[0] = v2lo(sd[0]), ln[0].sd[1] = v2lo(sd[1]), ln[1].sd[0] = v2hi(sd[0]), ln[1].sd[1] = v2hi(sd[1]);
  ln[0].rmm = measure42(ln[0].sr, 6.0 * DBL_EPSILON * v2lo(nJ), rtol, &ln[0].rank_rme);
  ln[1].rmm = measure42(ln[1].sr, 6.0 * DBL_EPSILON * v2hi(nJ), rtol, &ln[1].rank_rme);
  ln[0].drmm = measure42(ln[0].sd, 6.0 * DBL_EPSILON * v2lo(nX), rtol, &ln[0].rank_drm);
  ln[1].drmm = measure42(ln[1].sd, 6.0 * DBL_EPSILON * v2hi(nX), rtol, &ln[1].rank_drm);
  ln[0].st_r = ln[0].st_d = ln[1].st_r = ln[1].st_d = DRM_OK;
  return 1;
}
#endif

/* a lane's results into configuration c's outputs, in the general path's order: an RME failure
 * first, with nothing written; then the RME's outputs; then a DRM failure */
static int lane_write(const lane *x, size_t c, double *drmm, double *rmm, int *rank_drm, int *rank_rme,
                      double *sv_drm, double *sv_rme) {
  if (x->st_r != DRM_OK) return x->st_r;
  rmm[c] = x->rmm;
  if (rank_rme != NULL) rank_rme[c] = x->rank_rme;
  if (sv_rme != NULL) sv_rme[2 * c] = x->sr[0], sv_rme[2 * c + 1] = x->sr[1];
  if (x->st_d != DRM_OK) return x->st_d;
  drmm[c] = x->drmm;
  if (rank_drm != NULL) rank_drm[c] = x->rank_drm;
  if (sv_drm != NULL) sv_drm[2 * c] = x->sd[0], sv_drm[2 * c + 1] = x->sd[1];
  return DRM_OK;
}

int drm__map_point_fixed(const double *M, const double *JjT, const double *JnT, double rtol, double *rmm,
                         int *rank_rme, double *sv_rme, double *drmm, int *rank_drm, double *sv_drm) {
  lane x;
  x.M = M, x.JjT = JjT, x.JnT = JnT;
  lanes_run(1, &x, rtol);
  return lane_write(&x, 0, drmm, rmm, rank_drm, rank_rme, sv_drm, sv_rme);
}

int drm__map_pair_fixed(const double *const *M, const double *const *JjT, const double *const *JnT, double rtol,
                        double *rmm, int *rank_rme, double *sv_rme, double *drmm, int *rank_drm, double *sv_drm,
                        int *st) {
  lane x[2];
  int l, packed = 0;
  for (l = 0; l < 2; ++l) x[l].M = M[l], x[l].JjT = JjT[l], x[l].JnT = JnT[l];
#if DRM__MAP_SSE2
  packed = lanes_run2(x, rtol);
#endif
  if (!packed) lanes_run(2, x, rtol);
  for (l = 0; l < 2; ++l) st[l] = lane_write(&x[l], (size_t)l, drmm, rmm, rank_drm, rank_rme, sv_drm, sv_rme);
  return packed;
}

/* the task rows of the two points' Jacobians, transposed (as drm_reconfiguration_map copies them) */
static void task_rows(const double *J, size_t rowsJ, const size_t *off, double *JjT, double *JnT) {
  int j;
  for (j = 0; j < 4; ++j) {
    const double *col = J + rowsJ * (size_t)j;
    JjT[j] = col[off[0]], JjT[4 + j] = col[off[1]], JnT[j] = col[off[2]], JnT[4 + j] = col[off[3]];
  }
}

/* drm__kernel_run(model, wk, kMJ, a, r, {q}, {M, J}), prepared by the map: q checked, the kernel's
 * status, the outputs checked, in that order and with its statuses. What the call would work out
 * again at every configuration is not: the kernel's sizes (q: 4; M then J: nout doubles, which the
 * work block lays back to back, so one pass checks both) */
static int kernel_mj(const drm_model *model, const drm_kernel *kr, drm_data *wk, drm_int a, drm_int r,
                     const double *q, double *M, double *J, size_t nout) {
  drm_int i;
  int st;
  double s = ((q[0] + q[1]) + q[2]) + q[3];
  /* drm__all_finite(4, q): a finite sum proves its terms finite */
  if (!(s - s == 0.0) && !drm__all_finite(4, q)) return DRM_ERR_NONFINITE;
  wk->arg[0] = q;
  for (i = 1; i < a; ++i) wk->arg[i] = NULL;
  wk->res[0] = M, wk->res[1] = J;
  for (i = 2; i < r; ++i) wk->res[i] = NULL;
  /* CasADi's kernel, or the loops' on a tree-backed model (drm_model.h), as drm_kernel_eval calls them */
  if (kr->eval != NULL) {
    if (kr->eval(wk->arg, wk->res, wk->iw, wk->w, 0) != 0) return DRM_ERR_KERNEL;
  } else if ((st = drm_tree_kernel(model->loops->tree, model->loops->points, model->loops->coupling, kr->kind,
                                   kr->point, wk->arg, wk->res, wk->w, wk->sz_w)) != DRM_OK) {
    return st;
  }
  return drm__all_finite(nout, M) ? DRM_OK : DRM_ERR_OVERFLOW;
}

int drm__map_fixed(const drm_model *model, drm_data *wk, const drm_map_spec *spec, int kMJ, drm_int a, drm_int r,
                   int count, const double *Q, double *drmm, double *rmm, int *rank_drm, int *rank_rme,
                   double *sv_drm, double *sv_rme, double *work, int *at) {
  /* work: M, J, Jj^T, Jn^T of each configuration of a round */
  size_t rowsJ = 6 * (size_t)model->npoints, block = 16 + rowsJ * 4 + 16, off[4];
  double *M[DRM__MAP_LANES], *J[DRM__MAP_LANES], *JjT[DRM__MAP_LANES], *JnT[DRM__MAP_LANES];
  lane ln[DRM__MAP_LANES];
  int c = 0, l, st = DRM_OK;
  off[0] = 6 * (size_t)spec->point_j + (size_t)spec->rows_j[0];
  off[1] = 6 * (size_t)spec->point_j + (size_t)spec->rows_j[1];
  off[2] = 6 * (size_t)spec->point_n + (size_t)spec->rows_n[0];
  off[3] = 6 * (size_t)spec->point_n + (size_t)spec->rows_n[1];
  for (l = 0; l < DRM__MAP_LANES; ++l) {
    M[l] = work + l * block;
    J[l] = M[l] + 16;
    JjT[l] = J[l] + rowsJ * 4;
    JnT[l] = JjT[l] + 8;
    ln[l].M = M[l], ln[l].JjT = JjT[l], ln[l].JnT = JnT[l];
  }
  while (c < count) {
    /* the kernel at c, c + 1, ... while there are configurations and it succeeds; after a failure
     * at c + l, the l before it alone, and the next round fails at c + l again (the kernel is a
     * function of q) */
    int nl = 1;
    for (l = 0; l < DRM__MAP_LANES && c + l < count; ++l) {
      st = kernel_mj(model, &model->kernels[kMJ], wk, a, r, Q + 4 * (size_t)(c + l), M[l], J[l], 16 + rowsJ * 4);
      if (st != DRM_OK) break;
      task_rows(J[l], rowsJ, off, JjT[l], JnT[l]);
      nl = l + 1;
    }
    if (l == 0) break; /* the kernel failed at c */
#if DRM__MAP_SSE2
    if (nl != 2 || !lanes_run2(ln, spec->rtol))
#endif
      lanes_run(nl, ln, spec->rtol);
    for (l = 0; l < nl; ++l, ++c)
      if ((st = lane_write(&ln[l], (size_t)c, drmm, rmm, rank_drm, rank_rme, sv_drm, sv_rme)) != DRM_OK) break;
    if (st != DRM_OK) break;
  }
  *at = c;
  return st;
}
