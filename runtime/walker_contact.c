/* walker_contact.c: the contact problem of one time step (docs/walker.md, "Contact").
 *
 * Rows. The foot contact points near the floor come in groups: points of one foot within FLAT_TOL
 * of the same height whose tangential rows agree to ROW_TOL lie on a flat stretch of sole and move
 * tangentially as one (on a root without yaw or roll the x rows of two sole points differ by
 * exactly their height difference, the y rows not at all), so a group has
 * two tangential rows (x, y), shared, and one normal row (z) per point. A joint near a stop gives
 * one row (+e_i at a lower stop, -e_i at an upper one). With A = M + h D = L L^T and the free
 * velocity v_free (no impulses), the rows' velocities after the step are u = W p + b,
 * W = J A^-1 J^T (the Delassus matrix), b = J v_free + gap / h on the normal rows: a point at
 * height z may close the gap within the step but not cross it.
 *
 * Law. For a group: p_n >= 0, u_n >= 0 and p_n u_n = 0 for each point; Coulomb's law on the
 * group's tangential impulse, |p_t| <= mu sum(p_n), sticking (u_t = 0) inside the cone and
 * sliding against u_t on its edge. For a stop: p >= 0, u >= 0, p u = 0.
 *
 * Solver. Gauss-Seidel over the blocks, each solved exactly given the others (walker__group: the
 * active normals and stick or slide enumerated, the slip direction a root in the angle), until a
 * sweep changes no row's velocity by more than solver_tol. Gauss-Seidel on Coulomb's law is not a
 * contraction everywhere: if it does not settle from the last step's impulses it starts again
 * from none, and if that fails too the step is solved on the convex relaxation of the cone
 * (Anitescu's, point by point), on which it converges; both are counted in the state. */
#include <math.h>
#include <string.h>

#include "internal.h"
#include "walker_internal.h"

/* a contact point or a joint this close to the floor or its stop, or closing in within the step,
 * takes part in the step's contact problem [m or rad] */
#define MARGIN 0.002
/* points of one foot within this of the same height share their tangential rows [m] */
#define FLAT_TOL 1e-5
/* ... if their tangential rows agree to this, entry by entry [m/rad or 1]: on a root that cannot
 * yaw or roll they differ by the height difference alone; on a free root two points of a sole
 * differ by their lever arms about the vertical, and each keeps its own rows (and its own cone) */
#define ROW_TOL 1e-4
#define PI_ 3.14159265358979323846
#define NSCAN 32 /* slip directions scanned for a bracket */
#define GMAX (2 + WGROUP)

/* L y = x (forward), L^T y = x (backward) on a column-major lower-triangular factor (n x n) */
static void lower_solve(int n, const double *L, double *x) {
  int i, k;
  for (i = 0; i < n; ++i) {
    double s = x[i];
    for (k = 0; k < i; ++k) s -= L[i + k * n] * x[k];
    x[i] = s / L[i + i * n];
  }
}

static void upper_solve(int n, const double *L, double *x) {
  int i, k;
  for (i = n - 1; i >= 0; --i) {
    double s = x[i];
    for (k = i + 1; k < n; ++k) s -= L[k + i * n] * x[k];
    x[i] = s / L[i + i * n];
  }
}

/* A x = r for a small dense A (n x n, column-major; overwritten): 1, or 0 if it is singular */
static int small_solve(int n, double *A, double *x) { return drm__lu_solve(n, A, x) == DRM_OK; }

/* ---- rows --------------------------------------------------------------------------------- */

static walker_block *new_block(walker_problem *pr, int kind) {
  walker_block *b = &pr->blk[pr->nb++];
  memset(b, 0, sizeof *b);
  b->kind = kind;
  b->row = pr->nr;
  return b;
}

/* the Jacobian row (x = 0, y = 1, z = 2) of contact c, entry of coordinate i */
static double jrow(const drm_walker *w, int c, int r, int i) {
  return w->Jc[3 * c + r + i * 3 * w->nc];
}

int walker__contact_rows(drm_walker *w, int group) {
  walker_problem *pr = &w->pr;
  const drm_walker_model *wm = w->wm;
  const double *q = w->s.q;
  int nv = w->nv, c, i, r, a, k, f;
  double h = w->h;
  pr->nb = pr->nr = 0;
  /* foot contacts: candidates, grouped by foot and height */
  for (f = 0; f < 2; ++f)
    for (c = 0; c < w->nc; ++c) {
      double z = w->Pc[2 + 3 * c], un = 0.0;
      walker_block *g = NULL;
      if (wm->contact_foot[c] != f) continue;
      if (w->p.fault == DRM_WALKER_FAULT_NO_SWING_FLOOR && f == 1) continue;
      for (i = 0; i < nv; ++i) un += jrow(w, c, 2, i) * w->vfree[i];
      if (!(z + h * (un < 0.0 ? un : 0.0) < MARGIN)) continue;
      if (group)
        for (a = 0; a < pr->nb && !g; ++a) {
          walker_block *b = &pr->blk[a];
          int same = b->kind == 0 && b->foot == f && b->npts < WGROUP;
          for (k = 0; k < b->npts && same; ++k) same = fabs(b->gap[k] - z) <= FLAT_TOL;
          for (i = 0; i < nv && same; ++i)
            for (r = 0; r < 2 && same; ++r) same = fabs(jrow(w, b->contact[0], r, i) - jrow(w, c, r, i)) <= ROW_TOL;
          if (same) g = b;
        }
      if (!g) {
        g = new_block(pr, 0);
        g->foot = f;
      }
      g->contact[g->npts] = c;
      g->gap[g->npts] = z;
      g->npts++;
    }
  /* rows of the groups (laid out once every group is complete) */
  for (a = 0; a < pr->nb; ++a) {
    walker_block *b = &pr->blk[a];
    b->row = pr->nr;
    b->nrows = 2 + b->npts;
    pr->nr += b->nrows;
  }
  if (w->p.limits)
    for (i = 0; i < nv; ++i) {
      double lo = w->p.lower[i], hi = w->p.upper[i], vf = w->vfree[i];
      int side;
      for (side = 0; side < 2; ++side) {
        double gap = side == 0 ? q[i] - lo : hi - q[i];
        double closing = side == 0 ? (vf < 0.0 ? vf : 0.0) : (vf > 0.0 ? -vf : 0.0);
        walker_block *b;
        if (!isfinite(side == 0 ? lo : hi) || !(gap + h * closing < MARGIN)) continue;
        b = new_block(pr, 1);
        b->index = i;
        b->sign = side == 0 ? 1 : -1;
        b->gap[0] = gap;
        b->npts = 1;
        b->nrows = 1;
        pr->nr += 1;
      }
    }
  for (a = 0; a < pr->nb; ++a) {
    const walker_block *b = &pr->blk[a];
    for (r = 0; r < b->nrows; ++r) {
      int row = b->row + r;
      double u = 0.0, gap = 0.0;
      int normal = b->kind == 1 || r >= 2;
      for (i = 0; i < nv; ++i) {
        double v = 0.0;
        if (b->kind == 1) {
          v = i == b->index ? (double)b->sign : 0.0;
        } else if (r < 2) {
          for (k = 0; k < b->npts; ++k) v += jrow(w, b->contact[k], r, i);
          v /= (double)b->npts; /* the points' rows agree to FLAT_TOL: their mean */
        } else {
          v = jrow(w, b->contact[r - 2], 2, i);
        }
        pr->J[row + i * WROWS] = v;
        u += v * w->vfree[i];
      }
      if (normal) gap = b->kind == 1 ? b->gap[0] : b->gap[r - 2];
      pr->ufree[row] = u;
      pr->gap_term[row] = normal ? (gap > 0.0 ? gap : w->p.erp * gap) / h : 0.0;
      pr->b[row] = u + pr->gap_term[row];
    }
  }
  /* the first guess: the last step's impulses of the same points and stops */
  for (a = 0; a < pr->nb; ++a) {
    const walker_block *b = &pr->blk[a];
    if (b->kind == 0) {
      pr->p[b->row] = pr->p[b->row + 1] = 0.0;
      for (k = 0; k < b->npts; ++k) {
        pr->p[b->row] += w->warm_c[b->contact[k]][0];
        pr->p[b->row + 1] += w->warm_c[b->contact[k]][1];
        pr->p[b->row + 2 + k] = w->warm_c[b->contact[k]][2];
      }
    } else {
      pr->p[b->row] = b->sign > 0 ? w->warm_lo[b->index] : w->warm_hi[b->index];
    }
  }
  /* Y = L^-1 J^T (nv x nr), W = Y^T Y */
  for (a = 0; a < pr->nr; ++a) {
    double *y = w->Y + a * WNV;
    for (i = 0; i < nv; ++i) y[i] = pr->J[a + i * WROWS];
    lower_solve(nv, w->L, y);
  }
  for (a = 0; a < pr->nr; ++a)
    for (r = 0; r <= a; ++r) {
      double s = 0.0;
      const double *ya = w->Y + a * WNV, *yr = w->Y + r * WNV;
      for (i = 0; i < nv; ++i) s += ya[i] * yr[i];
      pr->W[a + r * WROWS] = pr->W[r + a * WROWS] = s;
    }
  for (a = 0; a < pr->nr; ++a) pr->W[a + a * WROWS] *= 1.0 + w->p.solver_reg;
  return DRM_OK;
}

/* ---- one group's Coulomb problem ---------------------------------------------------------- */

/* u = W p + b over a group's rows: (W: n x n at leading dimension ld; rows 0, 1 tangential, then
 * the normals) */
static void group_u(int n, const double *W, int ld, const double *b, const double *p, double *u) {
  int i, j;
  for (i = 0; i < n; ++i) {
    double s = b[i];
    for (j = 0; j < n; ++j) s += W[i + j * ld] * p[j];
    u[i] = s;
  }
}

/* does p solve the group's law with the normals in mask active? (tangential state checked by the
 * caller) */
static int normals_ok(int k, int mask, const double *p, const double *u, double pscale, double uscale) {
  int j;
  for (j = 0; j < k; ++j) {
    if (mask & (1 << j)) {
      if (p[2 + j] < -1e-12 * pscale) return 0;
    } else if (u[2 + j] < -1e-12 * uscale) {
      return 0;
    }
  }
  return 1;
}

/* sliding along d = (cos th, sin th) with the normals in mask active: p_t = -mu S d (S the sum of
 * the active normals), u_n = 0 on the active normals gives them; then the tangential velocity
 * must lie along +d (cross = 0, dot >= 0). 0 where that system is singular. */
static int slide_at(int k, int mask, const double *W, int ld, const double *b, double mu, double th, double *p,
                    double *u, double *cross, double *dot) {
  int n = 2 + k, act[WGROUP], na = 0, i, j;
  double A[WGROUP * WGROUP], x[WGROUP], dx = cos(th), dy = sin(th);
  for (j = 0; j < k; ++j)
    if (mask & (1 << j)) act[na++] = 2 + j;
  /* (W_AA - mu W_At d 1^T) p_A = -b_A */
  for (i = 0; i < na; ++i) {
    double wtd = W[act[i]] * dx + W[act[i] + ld] * dy;
    for (j = 0; j < na; ++j) A[i + j * na] = W[act[i] + act[j] * ld] - mu * wtd;
    x[i] = -b[act[i]];
  }
  if (!small_solve(na, A, x)) return 0;
  for (i = 0; i < n; ++i) p[i] = 0.0;
  {
    double S = 0.0;
    for (i = 0; i < na; ++i) p[act[i]] = x[i], S += x[i];
    p[0] = -mu * S * dx;
    p[1] = -mu * S * dy;
  }
  group_u(n, W, ld, b, p, u);
  *cross = u[0] * dy - u[1] * dx;
  *dot = u[0] * dx + u[1] * dy;
  return 1;
}

int walker__group(int k, const double *W, int ld, const double *b, double mu, double *p) {
  int n = 2 + k, mask, i, j, it, pass;
  double u[GMAX], bscale = 0.0, wscale = 0.0, pscale, uscale;
  for (i = 0; i < n; ++i) {
    p[i] = 0.0;
    if (fabs(b[i]) > bscale) bscale = fabs(b[i]);
    if (W[i + i * ld] > wscale) wscale = W[i + i * ld];
  }
  uscale = bscale + 1e-300;
  pscale = wscale > 0.0 ? bscale / wscale + 1e-300 : 1e-300;
  /* no load: every normal separating or resting */
  for (j = 0; j < k && b[2 + j] >= 0.0; ++j) {
  }
  if (j == k) return 1;
  /* every set of active normals, fewest first, sticking (one small solve each: the usual case),
   * then the same sets sliding (a scan and a root each) */
  for (pass = 1; pass <= k; ++pass)
    for (mask = 1; mask < (1 << k); ++mask) {
      int cnt = 0, act[GMAX], na = 0;
      double A[GMAX * GMAX], x[GMAX], S = 0.0;
      for (j = 0; j < k; ++j) cnt += (mask >> j) & 1;
      if (cnt != pass) continue;
      act[na++] = 0;
      act[na++] = 1;
      for (j = 0; j < k; ++j)
        if (mask & (1 << j)) act[na++] = 2 + j;
      for (i = 0; i < na; ++i) {
        for (j = 0; j < na; ++j) A[i + j * na] = W[act[i] + act[j] * ld];
        x[i] = -b[act[i]];
      }
      if (!small_solve(na, A, x)) continue;
      for (i = 0; i < n; ++i) p[i] = 0.0;
      for (i = 0; i < na; ++i) p[act[i]] = x[i];
      for (j = 0; j < k; ++j) S += p[2 + j];
      group_u(n, W, ld, b, p, u);
      if (S > 0.0 && sqrt(p[0] * p[0] + p[1] * p[1]) <= mu * S && normals_ok(k, mask, p, u, pscale, uscale)) {
        for (j = 0; j < k; ++j)
          if (p[2 + j] < 0.0) p[2 + j] = 0.0;
        return 1;
      }
    }
  for (pass = 1; pass <= k; ++pass)
    for (mask = 1; mask < (1 << k); ++mask) {
      int cnt = 0, s;
      double th[NSCAN + 1], cr[NSCAN + 1], dt[NSCAN + 1];
      int ok[NSCAN + 1];
      for (j = 0; j < k; ++j) cnt += (mask >> j) & 1;
      if (cnt != pass) continue;
      /* the samples sit between the axis directions (a planar slip's root lies on the x axis: a
       * sample there could round to either side of zero); the last interval wraps around */
      for (s = 0; s <= NSCAN; ++s) {
        th[s] = -PI_ + 2.0 * PI_ * ((double)s + 0.5) / (double)NSCAN;
        ok[s] = slide_at(k, mask, W, ld, b, mu, th[s], p, u, &cr[s], &dt[s]);
      }
      for (s = 0; s < NSCAN; ++s) {
        double lo, hi, clo, chi, a = 0.0, c = 0.0, d = 0.0;
        int side = 0;
        if (!ok[s] || !ok[s + 1] || (cr[s] <= 0.0) == (cr[s + 1] <= 0.0) || (dt[s] <= 0.0 && dt[s + 1] <= 0.0))
          continue;
        lo = th[s], hi = th[s + 1], clo = cr[s], chi = cr[s + 1];
        for (it = 0; it < 100; ++it) {
          a = (lo * chi - hi * clo) / (chi - clo);
          if (!(a > lo && a < hi)) a = 0.5 * (lo + hi);
          if (!slide_at(k, mask, W, ld, b, mu, a, p, u, &c, &d)) break;
          if (c == 0.0 || hi - lo < 1e-15 || fabs(c) <= 1e-15 * uscale) break;
          if ((c <= 0.0) == (clo <= 0.0)) {
            lo = a, clo = c;
            if (side == -1) chi *= 0.5;
            side = -1;
          } else {
            hi = a, chi = c;
            if (side == 1) clo *= 0.5;
            side = 1;
          }
        }
        if (slide_at(k, mask, W, ld, b, mu, a, p, u, &c, &d) && d >= 0.0 && normals_ok(k, mask, p, u, pscale, uscale)) {
          double S = 0.0;
          for (j = 0; j < k; ++j) S += p[2 + j];
          if (S > 0.0) {
            for (j = 0; j < k; ++j)
              if (p[2 + j] < 0.0) p[2 + j] = 0.0;
            return 1;
          }
        }
      }
    }
  /* no solution of the exact law (a Painleve-like configuration; counted by the caller) */
#ifdef WALKER_DEBUG
  {
    extern void walker_debug_fail(int k, const double *W, int ld, const double *b, double mu);
    walker_debug_fail(k, W, ld, b, mu);
  }
#endif
  for (i = 0; i < n; ++i) p[i] = 0.0;
  return 0;
}

/* ---- the convex relaxation of one point (the fallback) ------------------------------------ */

/* minimise p' W p / 2 + p' b over the cone |p_t| <= mu p_n (rows x, y, z): the minimiser on the
 * cone's surface along the direction th has p_n = -g.b / g'Wg, g = (mu cos th, mu sin th, 1) */
static double cone_value(const double *W, int ld, const double *b, double mu, double th, double *pn) {
  double g[3], gwg = 0.0, gb;
  int i, j;
  g[0] = mu * cos(th), g[1] = mu * sin(th), g[2] = 1.0;
  for (i = 0; i < 3; ++i)
    for (j = 0; j < 3; ++j) gwg += g[i] * W[i + j * ld] * g[j];
  gb = g[0] * b[0] + g[1] * b[1] + g[2] * b[2];
  if (!(gb < 0.0) || !(gwg > 0.0)) {
    *pn = 0.0;
    return 0.0;
  }
  *pn = -gb / gwg;
  return -0.5 * gb * gb / gwg;
}

static void cone_qp(const double *W, int ld, const double *b, double mu, double *p) {
  double best = 0.0, bth = 0.0, pn = 0.0, lo, hi, A[9], x[3];
  int k, it, i, j;
  for (i = 0; i < 3; ++i) {
    for (j = 0; j < 3; ++j) A[i + 3 * j] = W[i + j * ld];
    x[i] = -b[i];
  }
  /* the unconstrained minimiser, if it lies in the cone */
  if (small_solve(3, A, x) && x[2] >= 0.0 && sqrt(x[0] * x[0] + x[1] * x[1]) <= mu * x[2]) {
    p[0] = x[0], p[1] = x[1], p[2] = x[2];
    return;
  }
  p[0] = p[1] = p[2] = 0.0;
  for (k = 0; k < NSCAN; ++k) {
    double th = -PI_ + 2.0 * PI_ * (double)k / (double)NSCAN, v = cone_value(W, ld, b, mu, th, &pn);
    if (v < best) best = v, bth = th;
  }
  if (best == 0.0) return; /* no direction lowers the objective: p = 0 */
  /* golden-section search around the best scanned direction (the value is smooth in the angle) */
  lo = bth - 2.0 * PI_ / NSCAN, hi = bth + 2.0 * PI_ / NSCAN;
  for (it = 0; it < 80 && hi - lo > 1e-13; ++it) {
    double m1 = hi - 0.6180339887498949 * (hi - lo), m2 = lo + 0.6180339887498949 * (hi - lo), n1, n2;
    if (cone_value(W, ld, b, mu, m1, &n1) < cone_value(W, ld, b, mu, m2, &n2))
      hi = m2;
    else
      lo = m1;
  }
  bth = 0.5 * (lo + hi);
  cone_value(W, ld, b, mu, bth, &pn);
  p[0] = mu * pn * cos(bth);
  p[1] = mu * pn * sin(bth);
  p[2] = pn;
}

/* ---- Gauss-Seidel ------------------------------------------------------------------------- */

/* sweeps from the impulses in pr->p, each block solved given the others; they end when one
 * changes no row's velocity (W dp) by more than tol [m/s]: returns 1 then. relaxed: the convex
 * relaxation (single-point groups only) */
static int sweeps(walker_problem *pr, double mu, int maxit, double tol, int pull, int relaxed) {
  double pold[WROWS];
  int it, a, j, r;
  for (it = 1; it <= maxit; ++it) {
    double change = 0.0;
    memcpy(pold, pr->p, sizeof(double) * (size_t)pr->nr);
    for (a = 0; a < pr->nb; ++a) {
      const walker_block *b = &pr->blk[a];
      double bb[GMAX], pn[GMAX];
      int r0 = b->row, nr = b->nrows;
      const double *Wb = pr->W + r0 + r0 * WROWS;
      for (r = 0; r < nr; ++r) {
        double s = pr->b[r0 + r];
        for (j = 0; j < pr->nr; ++j)
          if (j < r0 || j >= r0 + nr) s += pr->W[r0 + r + j * WROWS] * pr->p[j];
        bb[r] = s;
      }
      if (b->kind == 0) {
        if (relaxed) {
          cone_qp(Wb, WROWS, bb, mu, pn);
        } else if (pull && b->gap[0] < 1e-4) {
          /* the fault: a group that touches holds its points, pulling if need be */
          double A[GMAX * GMAX];
          int i2;
          for (r = 0; r < nr; ++r) {
            for (i2 = 0; i2 < nr; ++i2) A[r + i2 * nr] = Wb[r + i2 * WROWS];
            pn[r] = -bb[r];
          }
          if (!small_solve(nr, A, pn)) walker__group(b->npts, Wb, WROWS, bb, mu, pn);
        } else if (!walker__group(b->npts, Wb, WROWS, bb, mu, pn)) {
          pr->local_fail++;
        }
      } else {
        double d = Wb[0];
        pn[0] = d > 0.0 && -bb[0] / d > 0.0 ? -bb[0] / d : 0.0;
      }
      for (r = 0; r < nr; ++r) pr->p[r0 + r] = pn[r];
    }
    for (a = 0; a < pr->nr; ++a) {
      double du = 0.0;
      for (j = 0; j < pr->nr; ++j) du += pr->W[a + j * WROWS] * (pr->p[j] - pold[j]);
      if (fabs(du) > change) change = fabs(du);
    }
    pr->iters += 1;
    pr->change = change;
    if (!drm__all_finite((size_t)pr->nr, pr->p)) return 0;
    if (change <= tol) return 1;
  }
  return 0;
}

int walker__contact_solve(drm_walker *w) {
  walker_problem *pr = &w->pr;
  int a, k, ok = 1;
  int pull = w->p.fault == DRM_WALKER_FAULT_PULL;
  pr->iters = 0;
  pr->change = 0.0;
  pr->restarted = pr->relaxed = 0;
  pr->local_fail = 0;
  if (pr->nr > 0) {
    ok = sweeps(pr, w->p.mu, w->p.solver_iter, w->p.solver_tol, pull, 0);
    if (!ok) {
      pr->restarted = 1;
      memset(pr->p, 0, sizeof(double) * (size_t)pr->nr);
      ok = sweeps(pr, w->p.mu, w->p.solver_iter, w->p.solver_tol, pull, 0);
    }
    if (!ok) {
      /* the convex relaxation, point by point */
      int st;
      pr->relaxed = 1;
      if ((st = walker__contact_rows(w, 0)) != DRM_OK) return st;
      memset(pr->p, 0, sizeof(double) * (size_t)pr->nr);
      ok = sweeps(pr, w->p.mu, 20 * w->p.solver_iter, w->p.solver_tol, pull, 1);
    }
    if (!drm__all_finite((size_t)pr->nr, pr->p)) return DRM_ERR_NONFINITE;
  }
  pr->converged = ok;
  /* the warm start of the next step: each point's share of its group's tangential impulse in
   * proportion to its normal impulse */
  memset(w->warm_c, 0, sizeof w->warm_c);
  memset(w->warm_lo, 0, sizeof w->warm_lo);
  memset(w->warm_hi, 0, sizeof w->warm_hi);
  for (a = 0; a < pr->nb; ++a) {
    const walker_block *b = &pr->blk[a];
    if (b->kind == 0) {
      double S = 0.0;
      for (k = 0; k < b->npts; ++k) S += pr->p[b->row + 2 + k];
      for (k = 0; k < b->npts; ++k) {
        double share = S > 0.0 ? pr->p[b->row + 2 + k] / S : 1.0 / b->npts;
        w->warm_c[b->contact[k]][0] = share * pr->p[b->row];
        w->warm_c[b->contact[k]][1] = share * pr->p[b->row + 1];
        w->warm_c[b->contact[k]][2] = pr->p[b->row + 2 + k];
      }
    } else if (b->sign > 0) {
      w->warm_lo[b->index] = pr->p[b->row];
    } else {
      w->warm_hi[b->index] = pr->p[b->row];
    }
  }
  return DRM_OK;
}

/* v+ = v_free + A^-1 J^T p = v_free + L^-T (Y p) */
void walker__apply_impulses(drm_walker *w, double *v) {
  walker_problem *pr = &w->pr;
  int nv = w->nv, i, a;
  double x[WNV];
  for (i = 0; i < nv; ++i) {
    double s = 0.0;
    for (a = 0; a < pr->nr; ++a) s += w->Y[i + a * WNV] * pr->p[a];
    x[i] = s;
  }
  upper_solve(nv, w->L, x);
  for (i = 0; i < nv; ++i) v[i] = w->vfree[i] + x[i];
}

/* the free velocity: v_free = A^-1 (M v + h f), A = M + h D factored into w->L */
int walker__free_velocity(drm_walker *w, const double *v) {
  int nv = w->nv, i, j, st;
  const double *D = w->m->damping;
  double h = w->h;
  for (j = 0; j < nv; ++j) {
    for (i = j; i < nv; ++i) w->L[i + j * nv] = w->M[i + j * nv];
    w->L[j + j * nv] += h * D[j];
  }
  if ((st = drm__cholesky(nv, w->L, w->L)) != DRM_OK) return st;
  for (i = 0; i < nv; ++i) {
    double s = 0.0;
    for (j = 0; j < nv; ++j) s += w->M[i + j * nv] * v[j];
    w->vfree[i] = s + h * w->f[i];
  }
  lower_solve(nv, w->L, w->vfree);
  upper_solve(nv, w->L, w->vfree);
  return drm__all_finite((size_t)nv, w->vfree) ? DRM_OK : DRM_ERR_NONFINITE;
}
