/* map_fixed.c: drm_reconfiguration_map for one shape, nv = 4 with two task rows on each point and
 * the combined mass_jacobians kernel (the 4-link arm's x-y maps: bench_manipulator, the paper's
 * figures), in fixed-size code.
 *
 * Every step of the general path (measures.c: project_out, singular_values, noise_floor, drop_noise,
 * measure_of; linalg.c: drm__cholesky, drm__cholesky_solve, drm__jacobi, drm__norm2) is written out
 * with its sizes known: the same operations on the same doubles in the same order, so the same
 * results bit for bit, statuses and the outputs written before a failure included
 * (runtime/tests/test_runtime.c, fuzz_measures and tests/test_map.py compare the two paths for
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
 * chains overlap in the processor (bench/README.md, issue 14 (e): 473 ns a configuration with one
 * chain at a time, 356 with a configuration's two side by side, 307 with two configurations'). */
#include <float.h>
#include <math.h>

#include "drm.h"
#include "internal.h"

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

/* drm__jacobi(4, 2, g, NULL) in three parts, so that two independent matrices can be rotated
 * side by side (their dependency chains of square roots and divisions then overlap in the
 * processor instead of waiting on each other): jac_begin scales, jac_sweep makes one sweep (one
 * column pair: one rotation, or the finding that there is none to make, returned as 1), jac_end
 * unscales. The scan for the largest entry takes the maxima in another order: the same value
 * for the finite entries the map feeds it (the kernel's checked outputs, finite solves, their
 * projections). */
typedef struct {
  double a0, a1, a2, a3, b0, b1, b2, b3, scale, alpha, beta;
} jac42;

static void jac_begin(jac42 *j, const double *g) {
  double amax;
  int e2;
  j->a0 = g[0], j->a1 = g[1], j->a2 = g[2], j->a3 = g[3], j->b0 = g[4], j->b1 = g[5], j->b2 = g[6], j->b3 = g[7];
  j->scale = 1.0;
  amax = max2(max2(max2(fabs(g[0]), fabs(g[1])), max2(fabs(g[2]), fabs(g[3]))),
              max2(max2(fabs(g[4]), fabs(g[5])), max2(fabs(g[6]), fabs(g[7]))));
  if (amax > 0.0 && (amax < 0x1p-400 || amax > 0x1p400)) {
    double sc;
    (void)frexp(amax, &e2);
    sc = j->scale = ldexp(1.0, -e2);
    j->a0 *= sc, j->a1 *= sc, j->a2 *= sc, j->a3 *= sc;
    j->b0 *= sc, j->b1 *= sc, j->b2 *= sc, j->b3 *= sc;
  }
}

static int jac_sweep(jac42 *j) {
  const double tol = 4.0 * DBL_EPSILON;
  double a0 = j->a0, a1 = j->a1, a2 = j->a2, a3 = j->a3, b0 = j->b0, b1 = j->b1, b2 = j->b2, b3 = j->b3;
  double alpha = a0 * a0 + a1 * a1 + a2 * a2 + a3 * a3, beta = b0 * b0 + b1 * b1 + b2 * b2 + b3 * b3;
  double gamma = 0.0 + a0 * b0 + a1 * b1 + a2 * b2 + a3 * b3, zeta, t, cs, sn;
  j->alpha = alpha, j->beta = beta;
  if (alpha == 0.0 || beta == 0.0 || fabs(gamma) <= tol * sqrt(alpha) * sqrt(beta)) return 1;
  zeta = (beta - alpha) / (2.0 * gamma);
  t = fabs(zeta) > 1e150 ? 0.5 / zeta : (zeta >= 0.0 ? 1.0 : -1.0) / (fabs(zeta) + sqrt(1.0 + zeta * zeta));
  cs = 1.0 / sqrt(1.0 + t * t);
  sn = cs * t;
  j->a0 = cs * a0 - sn * b0, j->b0 = sn * a0 + cs * b0;
  j->a1 = cs * a1 - sn * b1, j->b1 = sn * a1 + cs * b1;
  j->a2 = cs * a2 - sn * b2, j->b2 = sn * a2 + cs * b2;
  j->a3 = cs * a3 - sn * b3, j->b3 = sn * a3 + cs * b3;
  return 0;
}

static void jac_end(const jac42 *j, double *g) {
  double sc = j->scale;
  g[0] = j->a0, g[1] = j->a1, g[2] = j->a2, g[3] = j->a3, g[4] = j->b0, g[5] = j->b1, g[6] = j->b2, g[7] = j->b3;
  if (sc != 1.0) {
    int i;
    for (i = 0; i < 8; ++i) g[i] /= sc;
  }
}

/* drm__jacobi(4, 2, ., NULL) on count (<= 2 DRM__MAP_LANES) independent matrices g[i] side by
 * side: each gets exactly the sweeps it would get alone, and its own status st[i]; sums[2 i],
 * sums[2 i + 1]: its columns' sums of squares as its last sweep found them (the columns it
 * returns) where it was not scaled, else -1 */
static void jacobi42_many(int count, double *const *g, int *st, double *sums) {
  jac42 x[2 * DRM__MAP_LANES];
  int done[2 * DRM__MAP_LANES], i, left = count, sweep;
  for (i = 0; i < count; ++i) jac_begin(&x[i], g[i]), done[i] = 0;
  for (sweep = 0; sweep < DRM__JACOBI_MAX_SWEEPS && left > 0; ++sweep)
    for (i = 0; i < count; ++i)
      if (!done[i] && jac_sweep(&x[i])) done[i] = 1, --left;
  for (i = 0; i < count; ++i) {
    st[i] = done[i] ? DRM_OK : DRM_ERR_NO_CONVERGENCE;
    sums[2 * i] = x[i].scale == 1.0 ? x[i].alpha : -1.0;
    sums[2 * i + 1] = x[i].scale == 1.0 ? x[i].beta : -1.0;
    jac_end(&x[i], g[i]);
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

/* the task rows of the two points' Jacobians, transposed (as drm_reconfiguration_map copies them) */
static void task_rows(const double *J, size_t rowsJ, const size_t *off, double *JjT, double *JnT) {
  int j;
  for (j = 0; j < 4; ++j) {
    const double *col = J + rowsJ * (size_t)j;
    JjT[j] = col[off[0]], JjT[4 + j] = col[off[1]], JnT[j] = col[off[2]], JnT[4 + j] = col[off[3]];
  }
}

int drm__map_fixed(const drm_model *model, drm_work *wk, const drm_map_spec *spec, int kMJ, drm_int a, drm_int r,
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
    const double *in[1];
    double *out[2];
    for (l = 0; l < DRM__MAP_LANES && c + l < count; ++l) {
      in[0] = Q + 4 * (size_t)(c + l);
      out[0] = M[l];
      out[1] = J[l];
      st = drm__kernel_run(model, wk, kMJ, a, r, in, out);
      if (st != DRM_OK) break;
      task_rows(J[l], rowsJ, off, JjT[l], JnT[l]);
      nl = l + 1;
    }
    if (l == 0) break; /* the kernel failed at c */
    lanes_run(nl, ln, spec->rtol);
    for (l = 0; l < nl; ++l, ++c)
      if ((st = lane_write(&ln[l], (size_t)c, drmm, rmm, rank_drm, rank_rme, sv_drm, sv_rme)) != DRM_OK) break;
    if (st != DRM_OK) break;
  }
  *at = c;
  return st;
}
