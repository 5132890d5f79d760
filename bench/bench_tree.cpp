/* bench_tree.cpp: runtime/tree.c's looped CRBA and RNEA against the straight-line generated kernels
 * and Pinocchio's C++ API, in one process, on the same configurations, interleaved.
 * bench/bench_tree.py builds and runs it (bench/README.md, bench-tree).
 *
 *   bench_tree ROBOT --urdf FILE [--reps N] [--ms T] [--tol X] [--tsv]
 *
 * ROBOT is an entry of the registry linked in (bench_tree.py writes it): a drm_tree table, and the
 * robot's straight-line drm_model when its C was compiled (NULL for a robot whose C is too large
 * to compile here: Talos). FILE is the model's exported URDF (joint order = q).
 *
 * First the check: at every configuration the tree's M, h, g and the combined call against
 * Pinocchio's (crba mirrored, nonLinearEffects of a zero-gravity copy, computeGeneralizedGravity)
 * and against the straight-line kernels, max |a - b| / max(max |b|, 1); exit 1 past --tol
 * (default 1e-12). Then the timing, as bench_pinocchio.cpp times (its calibration and median of
 * interleaved repetitions, the order reversed on odd ones; inputs cycle through 16 configurations
 * drawn as bench_kernels.c draws them). Ours are called bare: the tree functions directly, the
 * kernels through the table's pointer (bench_pinocchio's "direct" column). The "hybrid" column is
 * codegen/tree.py's straight-line bodies function (the links' S and world inertias, constants
 * folded, code linear in nv) followed by tree.c's recursive halves (drm_tree_*_bodies). */
#include <time.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <functional>
#include <string>
#include <utility>
#include <vector>

#include "drm_model.h"
#include "tree.h"
#include "pinocchio/parsers/urdf.hpp"
#include "pinocchio/algorithm/crba.hpp"
#include "pinocchio/algorithm/rnea.hpp"

struct bench_tree_entry {
  const char *name;
  const drm_model *(*model)(void); /* NULL: no straight-line kernels linked in */
  const drm_tree *(*tree)(void);
  drm_eval_fn bodies; /* codegen/tree.py's <m>_tree_bodies: S (6 x nv), B (10 x nv) from q */
  drm_work_fn bodies_work;
};
/* bench_tree.py's registry, terminated by {NULL, NULL, NULL} */
extern "C" const bench_tree_entry bench_tree_models[];

namespace {

const int NQ = 16;
volatile double bench_sink;
int bench_failed = 0;

double now_ns() {
  struct timespec ts;
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return (double)ts.tv_sec * 1e9 + (double)ts.tv_nsec;
}

double uniform(unsigned long *state, double lo, double hi) {
  *state = *state * 6364136223846793005UL + 1442695040888963407UL;
  return lo + (hi - lo) * (double)((*state >> 11) & ((1UL << 53) - 1)) / 9007199254740992.0;
}

typedef std::function<double(long)> Loop;

struct Timed {
  std::string label;
  Loop loop;
  long n = 1;
  std::vector<double> per;
  double median() const {
    std::vector<double> s(per);
    std::sort(s.begin(), s.end());
    size_t k = s.size();
    return k == 0 ? NAN : (k % 2 ? s[k / 2] : 0.5 * (s[k / 2 - 1] + s[k / 2]));
  }
  double min() const { return per.empty() ? NAN : *std::min_element(per.begin(), per.end()); }
};

void calibrate(Timed &t, double target_ns) {
  long n = 1;
  double el = 0.0;
  for (;;) {
    double t0 = now_ns();
    bench_sink = t.loop(n);
    el = now_ns() - t0;
    if (el > 1e6 || el > 0.1 * target_ns || n > (1L << 40)) break;
    n *= 2;
  }
  n = (long)((double)n * target_ns / (el > 1.0 ? el : 1.0));
  t.n = n < 1 ? 1 : n;
}

void run_once(Timed &t) {
  double t0 = now_ns();
  bench_sink = t.loop(t.n);
  t.per.push_back((now_ns() - t0) / (double)t.n);
}

double rel_err(const double *a, const double *b, size_t n) {
  double err = 0.0, scale = 1.0;
  for (size_t i = 0; i < n; ++i) {
    err = std::max(err, std::fabs(a[i] - b[i]));
    scale = std::max(scale, std::fabs(b[i]));
  }
  return err / scale;
}

/* one straight-line kernel through the table's pointer */
struct Direct {
  drm_eval_fn eval = nullptr;
  std::vector<const double *> arg;
  std::vector<double *> res;
  drm_int *iw = nullptr;
  double *w = nullptr;
  int n_in = 0;
  bool setup(const drm_model *m, drm_data *wk, int k, std::vector<double *> outs) {
    if (k < 0 || k >= m->nkernels) return false;
    const drm_kernel &kr = m->kernels[k];
    drm_int a = 0, r = 0, siw = 0, sw = 0;
    if (kr.work(&a, &r, &siw, &sw) != 0 || (size_t)siw > wk->sz_iw || (size_t)sw > wk->sz_w) return false;
    if ((int)outs.size() != kr.n_out || a < kr.n_in || r < kr.n_out) return false;
    eval = kr.eval;
    n_in = kr.n_in;
    arg.assign((size_t)a, nullptr);
    res.assign((size_t)r, nullptr);
    for (size_t i = 0; i < outs.size(); ++i) res[i] = outs[i];
    iw = wk->iw;
    w = wk->w;
    return true;
  }
  int operator()(const double *q, const double *qd) {
    arg[0] = q;
    if (n_in > 1) arg[1] = qd;
    return eval(arg.data(), res.data(), iw, w, 0);
  }
};

}  // namespace

int main(int argc, char **argv) {
  const char *name = NULL, *urdf = NULL;
  int reps = 15;
  double target_ms = 10.0, tol = 1e-12;
  bool tsv = false;
  for (int i = 1; i < argc; ++i) {
    if (strcmp(argv[i], "--urdf") == 0 && i + 1 < argc) urdf = argv[++i];
    else if (strcmp(argv[i], "--reps") == 0 && i + 1 < argc) reps = atoi(argv[++i]);
    else if (strcmp(argv[i], "--ms") == 0 && i + 1 < argc) target_ms = atof(argv[++i]);
    else if (strcmp(argv[i], "--tol") == 0 && i + 1 < argc) tol = atof(argv[++i]);
    else if (strcmp(argv[i], "--tsv") == 0) tsv = true;
    else if (argv[i][0] != '-' && name == NULL) name = argv[i];
    else {
      fprintf(stderr, "usage: bench_tree ROBOT --urdf FILE [--reps N] [--ms T] [--tol X] [--tsv]\n");
      return 2;
    }
  }
  const bench_tree_entry *ent = NULL;
  for (const bench_tree_entry *e = bench_tree_models; e->name != NULL; ++e)
    if (name != NULL && strcmp(e->name, name) == 0) ent = e;
  if (ent == NULL || urdf == NULL || reps < 1 || !(target_ms > 0.0)) {
    fprintf(stderr, "usage: bench_tree ROBOT --urdf FILE [--reps N] [--ms T] [--tol X] [--tsv]; robots:");
    for (const bench_tree_entry *e = bench_tree_models; e->name != NULL; ++e) fprintf(stderr, " %s", e->name);
    fprintf(stderr, "\n");
    return 2;
  }
  const drm_tree *tr = ent->tree();
  const drm_model *mdl = ent->model ? ent->model() : NULL;
  if (drm_tree_check(tr) != DRM_OK) {
    fprintf(stderr, "bench_tree: %s's tree table is not usable\n", name);
    return 1;
  }
  const int nv = tr->nv;
  if (mdl != NULL && mdl->nv != nv) {
    fprintf(stderr, "bench_tree: the tree has nv %d, the model %d\n", nv, mdl->nv);
    return 1;
  }

  pinocchio::Model model;
  try {
    pinocchio::urdf::buildModel(std::string(urdf), model);
  } catch (const std::exception &ex) {
    fprintf(stderr, "bench_tree: cannot load %s: %s\n", urdf, ex.what());
    return 1;
  }
  if (model.nq != nv || model.nv != nv) {
    fprintf(stderr, "bench_tree: the URDF has nq %d, nv %d; the tree nv %d\n", model.nq, model.nv, nv);
    return 1;
  }
  model.gravity.linear() = Eigen::Vector3d(tr->gravity[0], tr->gravity[1], tr->gravity[2]);
  pinocchio::Model model0 = model;
  model0.gravity.setZero();
  pinocchio::Data data(model), data0(model0);

  std::vector<double> qs((size_t)NQ * nv), qds((size_t)NQ * nv);
  unsigned long rng = 12345UL;
  for (size_t i = 0; i < qs.size(); ++i) {
    qs[i] = uniform(&rng, -1.5, 1.5);
    qds[i] = uniform(&rng, -1.0, 1.0);
  }
  std::vector<Eigen::VectorXd> Q(NQ), V(NQ);
  for (int j = 0; j < NQ; ++j) {
    Q[j] = Eigen::Map<const Eigen::VectorXd>(&qs[(size_t)j * nv], nv);
    V[j] = Eigen::Map<const Eigen::VectorXd>(&qds[(size_t)j * nv], nv);
  }
  const size_t NN = (size_t)nv * nv;
  const size_t nw = drm_tree_work_size(tr);
  std::vector<double> tw(nw), tM(NN), th(nv), tg(nv), cM(NN), ch(nv), cg(nv);

  /* the hybrid: the straight-line bodies function, then the C's recursive halves */
  std::vector<double> hS(6 * (size_t)nv), hB(10 * (size_t)nv), yM(NN), yh(nv), yg(nv);
  std::vector<const double *> b_arg;
  std::vector<double *> b_res;
  std::vector<drm_int> b_iw;
  std::vector<double> b_w;
  {
    drm_int a = 0, r = 0, siw = 0, sw = 0;
    if (ent->bodies_work(&a, &r, &siw, &sw) != 0 || a < 1 || r < 2) {
      fprintf(stderr, "bench_tree: the bodies function's work query failed\n");
      return 1;
    }
    b_arg.assign((size_t)a, nullptr);
    b_res.assign((size_t)r, nullptr);
    b_res[0] = hS.data();
    b_res[1] = hB.data();
    b_iw.resize((size_t)siw + 1);
    b_w.resize((size_t)sw + 1);
  }
  auto bodies = [&](const double *q) {
    b_arg[0] = q;
    return ent->bodies(b_arg.data(), b_res.data(), b_iw.data(), b_w.data(), 0);
  };
  auto hyb_M = [&](const double *q) {
    const int st = bodies(q); /* first: the halves read its outputs */
    return st | drm_tree_mass_matrix_bodies(tr, hS.data(), hB.data(), yM.data(), tw.data(), nw);
  };
  auto hyb_h = [&](const double *q, const double *qd) {
    const int st = bodies(q);
    return st | drm_tree_bias_bodies(tr, hS.data(), hB.data(), qd, yh.data(), tw.data(), nw);
  };
  auto hyb_g = [&](const double *q) {
    const int st = bodies(q);
    return st | drm_tree_gravity_bodies(tr, hS.data(), hB.data(), yg.data(), tw.data(), nw);
  };
  auto hyb_mbg = [&](const double *q, const double *qd) {
    int st = bodies(q);
    st |= drm_tree_mass_matrix_bodies(tr, hS.data(), hB.data(), yM.data(), tw.data(), nw);
    st |= drm_tree_bias_bodies(tr, hS.data(), hB.data(), qd, yh.data(), tw.data(), nw);
    return st | drm_tree_gravity_bodies(tr, hS.data(), hB.data(), yg.data(), tw.data(), nw);
  };

  /* the straight-line kernels, when linked in */
  std::vector<double> wbuf;
  drm_data wk;
  Direct kM, kh, kg, kmbg;
  std::vector<double> sM(NN), sh(nv), sg(nv), bM(NN), bh(nv), bg(nv);
  if (mdl != NULL) {
    size_t ndata = drm_data_work_size(mdl);
    wbuf.resize(ndata ? ndata : 1);
    bool ok = ndata > 0 && drm_data_init(&wk, mdl, wbuf.data(), ndata) == DRM_OK;
    ok = ok && kM.setup(mdl, &wk, drm_find_kernel(mdl, DRM_KERNEL_MASS_MATRIX, -1), {sM.data()}) &&
         kh.setup(mdl, &wk, drm_find_kernel(mdl, DRM_KERNEL_BIAS, -1), {sh.data()}) &&
         kg.setup(mdl, &wk, drm_find_kernel(mdl, DRM_KERNEL_GRAVITY, -1), {sg.data()}) &&
         kmbg.setup(mdl, &wk, drm_find_kernel(mdl, DRM_KERNEL_MASS_BIAS_GRAVITY, -1), {bM.data(), bh.data(), bg.data()});
    if (!ok) {
      fprintf(stderr, "bench_tree: the model's M, h, g or mass_bias_gravity kernels cannot be set up\n");
      return 1;
    }
  }

  /* ---- the check ---- */
  double e_pin[4] = {0, 0, 0, 0}, e_sl[3] = {0, 0, 0}, e_hyb = 0.0;
  for (int j = 0; j < NQ; ++j) {
    const double *q = &qs[(size_t)j * nv], *qd = &qds[(size_t)j * nv];
    if (drm_tree_mass_matrix(tr, q, tM.data(), tw.data(), nw) || drm_tree_bias(tr, q, qd, th.data(), tw.data(), nw) ||
        drm_tree_gravity(tr, q, tg.data(), tw.data(), nw) ||
        drm_tree_mass_bias_gravity(tr, q, qd, cM.data(), ch.data(), cg.data(), tw.data(), nw)) {
      fprintf(stderr, "bench_tree: a tree call failed\n");
      return 1;
    }
    if (hyb_mbg(q, qd) != 0) {
      fprintf(stderr, "bench_tree: the hybrid failed\n");
      return 1;
    }
    e_hyb = std::max({e_hyb, rel_err(yM.data(), tM.data(), NN), rel_err(yh.data(), th.data(), nv),
                      rel_err(yg.data(), tg.data(), nv)});
    Eigen::MatrixXd M = pinocchio::crba(model, data, Q[j]);
    M.triangularView<Eigen::StrictlyLower>() = M.transpose().triangularView<Eigen::StrictlyLower>();
    const Eigen::VectorXd h = pinocchio::nonLinearEffects(model0, data0, Q[j], V[j]);
    const Eigen::VectorXd g = pinocchio::computeGeneralizedGravity(model, data, Q[j]);
    e_pin[0] = std::max(e_pin[0], rel_err(tM.data(), M.data(), NN));
    e_pin[1] = std::max(e_pin[1], rel_err(th.data(), h.data(), nv));
    e_pin[2] = std::max(e_pin[2], rel_err(tg.data(), g.data(), nv));
    e_pin[3] = std::max({e_pin[3], rel_err(cM.data(), M.data(), NN), rel_err(ch.data(), h.data(), nv),
                         rel_err(cg.data(), g.data(), nv)});
    if (mdl != NULL) {
      if (kM(q, qd) || kh(q, qd) || kg(q, qd) || kmbg(q, qd)) {
        fprintf(stderr, "bench_tree: a kernel failed\n");
        return 1;
      }
      e_sl[0] = std::max(e_sl[0], rel_err(tM.data(), sM.data(), NN));
      e_sl[1] = std::max(e_sl[1], rel_err(th.data(), sh.data(), nv));
      e_sl[2] = std::max(e_sl[2], rel_err(tg.data(), sg.data(), nv));
    }
  }
  printf("bench_tree: %s (nv %d) against Pinocchio %s on %s\n", name, nv, PINOCCHIO_VERSION, urdf);
  printf("  check at %d configurations, max |a - b| / max(max |b|, 1), tolerance %g:\n", NQ, tol);
  printf("  tree vs Pinocchio: M %.2e, h %.2e, g %.2e, combined %.2e\n", e_pin[0], e_pin[1], e_pin[2], e_pin[3]);
  if (mdl != NULL)
    printf("  tree vs straight-line kernels: M %.2e, h %.2e, g %.2e\n", e_sl[0], e_sl[1], e_sl[2]);
  else
    printf("  (no straight-line kernels linked in for %s)\n", name);
  printf("  hybrid (bodies function + recursive halves) vs tree: M, h, g %.2e\n", e_hyb);
  bool pass = e_hyb <= tol;
  for (double e : e_pin) pass = pass && e <= tol;
  for (double e : e_sl) pass = pass && e <= tol;
  if (!pass) {
    printf("bench_tree: FAIL beyond %g\n", tol);
    return 1;
  }

  /* ---- the timed loops: rows M, h, g, M+h+g; in each, tree, straight-line, Pinocchio's ways ---- */
  const double *QS = qs.data(), *QDS = qds.data();
  double *W = tw.data();
#define LOOP(stmt, out)                                                      \
  [&, QS, QDS](long n) {                                                     \
    double acc = 0.0;                                                        \
    for (long i = 0; i < n; ++i) {                                           \
      const int j = (int)(i % NQ);                                           \
      const double *q = QS + (size_t)j * nv, *qd = QDS + (size_t)j * nv;     \
      (void)q;                                                               \
      (void)qd;                                                              \
      if ((stmt) != 0) bench_failed = 1;                                     \
      acc += (out)[j % 2];                                                   \
    }                                                                        \
    return acc;                                                              \
  }
  struct Row {
    std::string quantity;
    Timed tree, hybrid, straight;
    std::vector<Timed> pin;
  };
  std::vector<Row> rows(4);
  rows[0].quantity = "M";
  rows[0].tree = Timed{"drm_tree_mass_matrix", LOOP(drm_tree_mass_matrix(tr, q, tM.data(), W, nw), tM), 1, {}};
  rows[0].hybrid = Timed{"bodies + drm_tree_mass_matrix_bodies", LOOP(hyb_M(q), yM), 1, {}};
  if (mdl) rows[0].straight = Timed{"mass_matrix kernel", LOOP(kM(q, qd), sM), 1, {}};
  rows[0].pin.push_back(Timed{"crba LOCAL", LOOP((pinocchio::crba(model, data, Q[j]), 0), data.M.data()), 1, {}});
  rows[0].pin.push_back(Timed{"crba WORLD",
                              LOOP((pinocchio::crba(model, data, Q[j], pinocchio::Convention::WORLD), 0), data.M.data()), 1, {}});
  rows[1].quantity = "h";
  rows[1].tree = Timed{"drm_tree_bias", LOOP(drm_tree_bias(tr, q, qd, th.data(), W, nw), th), 1, {}};
  rows[1].hybrid = Timed{"bodies + drm_tree_bias_bodies", LOOP(hyb_h(q, qd), yh), 1, {}};
  if (mdl) rows[1].straight = Timed{"bias kernel", LOOP(kh(q, qd), sh), 1, {}};
  rows[1].pin.push_back(Timed{"nonLinearEffects, zero-gravity model",
                              LOOP((pinocchio::nonLinearEffects(model0, data0, Q[j], V[j]), 0), data0.nle.data()), 1, {}});
  rows[2].quantity = "g";
  rows[2].tree = Timed{"drm_tree_gravity", LOOP(drm_tree_gravity(tr, q, tg.data(), W, nw), tg), 1, {}};
  rows[2].hybrid = Timed{"bodies + drm_tree_gravity_bodies", LOOP(hyb_g(q), yg), 1, {}};
  if (mdl) rows[2].straight = Timed{"gravity kernel", LOOP(kg(q, qd), sg), 1, {}};
  rows[2].pin.push_back(Timed{"computeGeneralizedGravity",
                              LOOP((pinocchio::computeGeneralizedGravity(model, data, Q[j]), 0), data.g.data()), 1, {}});
  rows[3].quantity = "M+h+g";
  rows[3].tree = Timed{"drm_tree_mass_bias_gravity",
                       LOOP(drm_tree_mass_bias_gravity(tr, q, qd, cM.data(), ch.data(), cg.data(), W, nw), cg), 1, {}};
  rows[3].hybrid = Timed{"bodies + the three halves", LOOP(hyb_mbg(q, qd), yg), 1, {}};
  if (mdl) rows[3].straight = Timed{"mass_bias_gravity kernel", LOOP(kmbg(q, qd), bg), 1, {}};
  rows[3].pin.push_back(Timed{"crba + nonLinearEffects(zero g) + computeGeneralizedGravity",
                              LOOP((pinocchio::crba(model, data, Q[j]), pinocchio::nonLinearEffects(model0, data0, Q[j], V[j]),
                                    pinocchio::computeGeneralizedGravity(model, data, Q[j]), 0),
                                   data.g.data()),
                              1, {}});
#undef LOOP
  std::vector<Timed *> all;
  for (Row &r : rows) {
    all.push_back(&r.tree);
    all.push_back(&r.hybrid);
    if (r.straight.loop) all.push_back(&r.straight);
    for (Timed &t : r.pin) all.push_back(&t);
  }
  for (Timed *t : all) calibrate(*t, target_ms * 1e6);
  for (int rep = 0; rep < reps; ++rep) {
    if (rep % 2 == 0)
      for (size_t i = 0; i < all.size(); ++i) run_once(*all[i]);
    else
      for (size_t i = all.size(); i-- > 0;) run_once(*all[i]);
  }
  if (bench_failed) {
    fprintf(stderr, "bench_tree: a call failed in a timed loop\n");
    return 1;
  }
  printf("\n  ns per call, median (min) of %d interleaved reps of ~%g ms loops\n", reps, target_ms);
  printf("  %-6s %18s %18s %18s %18s %9s %9s %9s\n", "", "tree", "hybrid", "straight-line", "Pinocchio", "tree/Pin",
         "tree/SL", "hyb/Pin");
  for (const Row &r : rows) {
    size_t best = 0;
    for (size_t i = 1; i < r.pin.size(); ++i)
      if (r.pin[i].median() < r.pin[best].median()) best = i;
    const double t = r.tree.median(), p = r.pin[best].median();
    const double s = r.straight.loop ? r.straight.median() : NAN;
    const double y = r.hybrid.median();
    printf("  %-6s %9.1f (%6.1f) %9.1f (%6.1f) %9.1f (%6.1f) %9.1f (%6.1f) %9.3f %9.3f %9.3f   Pin.: %s\n",
           r.quantity.c_str(), t, r.tree.min(), y, r.hybrid.min(), s, r.straight.loop ? r.straight.min() : NAN, p,
           r.pin[best].min(), t / p, t / s, y / p, r.pin[best].label.c_str());
    if (tsv) printf("tsv\t%s\t%d\t%s\t%.1f\t%.1f\t%.1f\t%.1f\n", name, nv, r.quantity.c_str(), t, s, p, y);
  }
  printf("  (sink %g)\n", bench_sink);
  return 0;
}
