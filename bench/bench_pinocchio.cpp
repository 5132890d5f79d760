/* bench_pinocchio.cpp: the generated humanoid kernels against Pinocchio's C++ API, in one process,
 * on the same configurations, with interleaved repetitions.
 *
 *   bench_pinocchio MODEL --urdf FILE --points FILE [--reps N] [--ms T] [--tol X] [--check-only]
 *   bench_pinocchio --list
 *
 * MODEL is a generated model linked in (the C files of generated/<MODEL>/, compiled with cc); FILE is its
 * exported URDF (generated/<MODEL>/<MODEL>.urdf, joint order = q), loaded with
 * pinocchio::urdf::buildModel; the points file has one named point a line, "name link x y z", as
 * generated/<MODEL>/manifest.json lists them (bench/bench.mk writes it). Each point becomes a
 * Pinocchio OP_FRAME on its link's body frame, translated by the offset.
 *
 * First a check: at every configuration, M, h, g and every point's J from our kernels (the single
 * kernels and the combined DYNAMICS kernel) against Pinocchio's, and each Pinocchio variant timed
 * below against the plain calls. The error printed is max |ours - theirs| / max(max |theirs|, 1)
 * (relative to the quantity's size, absolute below 1 in SI units), as in tests/codegen/test_humanoid_model.py;
 * the program exits 1 if any exceeds --tol (default 1e-9).
 *
 * Then the timing: each figure is the median (and min) over N repetitions (default 15) of a loop
 * calibrated to take about T ms (default 10), timed with clock_gettime(CLOCK_MONOTONIC), as in
 * bench_kernels.c. Inputs cycle through NQ configurations drawn as bench_kernels.c draws them, and
 * every loop folds one output into a volatile sink. Repetitions are interleaved: repetition r runs
 * every loop once, ours and Pinocchio's alternating, in an order reversed on odd r, so that a slow
 * phase of a shared machine hits both sides alike.
 *
 * Ours: the CasADi function called directly through the model table's pointer (as bench_kernels'
 * "direct" column); the drm_kernel_eval column adds the runtime's checks (input and output
 * finiteness). Pinocchio: its C++ API, by default its algorithms compiled from the headers into
 * this program (bench.mk's BENCH_PIN_INSTANTIATION=0), or, built with
 * PINOCCHIO_ENABLE_TEMPLATE_INSTANTIATION, the explicit instantiations in the wheel's
 * libpinocchio_default.so.
 *
 * This one source is compiled twice: with -DBENCH_PIN_REGISTRY it is the list of models linked in
 * (DRM_BENCH_MODELS, X(name) entries; no Pinocchio), and without it the program proper, so that
 * changing the list of models does not recompile the Pinocchio part. */
#include <cstddef>
#include <cstdio>

#include "drm_model.h"

struct bench_model_entry {
  const char *name;
  const drm_model *(*get)(void);
};
/* the models linked in, from the registry object; terminated by {NULL, NULL} */
extern "C" const bench_model_entry bench_pin_models[];

#ifdef BENCH_PIN_REGISTRY
/* ---- the registry ------------------------------------------------------------------------- */
#ifndef DRM_BENCH_MODELS
#define DRM_BENCH_MODELS X(humanoid_r_toe)
#endif
#define X(name) extern "C" const drm_model *drm_model_##name##_get(void);
DRM_BENCH_MODELS
#undef X
extern "C" const bench_model_entry bench_pin_models[] = {
#define X(name) {#name, drm_model_##name##_get},
    DRM_BENCH_MODELS
#undef X
    {NULL, NULL}};

#else
/* ---- the program --------------------------------------------------------------------------- */
#include <time.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <functional>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include "pinocchio/parsers/urdf.hpp"

#include "pinocchio/algorithm/compute-all-terms.hpp"
#include "pinocchio/algorithm/crba.hpp"
#include "pinocchio/algorithm/frames.hpp"
#include "pinocchio/algorithm/jacobian.hpp"
#include "pinocchio/algorithm/joint-configuration.hpp"
#include "pinocchio/algorithm/rnea.hpp"

#ifdef PINOCCHIO_ENABLE_TEMPLATE_INSTANTIATION
#define BENCH_PIN_MODE "the wheel's libpinocchio_default.so (explicit template instantiations)"
#else
#define BENCH_PIN_MODE "header-only (algorithms compiled into this program)"
#endif
#ifndef BENCH_PIN_CXXFLAGS
#define BENCH_PIN_CXXFLAGS "?"
#endif
#ifndef BENCH_GEN_CFLAGS_STR
#define BENCH_GEN_CFLAGS_STR "?"
#endif

namespace {

const int NQ = 16; /* configurations cycled through */
volatile double bench_sink;
int bench_failed = 0; /* a kernel returned nonzero inside a timed loop */

double now_ns() {
  struct timespec ts;
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return (double)ts.tv_sec * 1e9 + (double)ts.tv_nsec;
}

/* bench_kernels.c's generator: uniform in [lo, hi) */
double uniform(unsigned long *state, double lo, double hi) {
  *state = *state * 6364136223846793005UL + 1442695040888963407UL;
  return lo + (hi - lo) * (double)((*state >> 11) & ((1UL << 53) - 1)) / 9007199254740992.0;
}

struct Point {
  std::string name, link;
  double offset[3];
  int index;                  /* in the model table */
  pinocchio::FrameIndex fid;  /* the frame added for it */
};

/* one generated kernel, called directly through the table's pointer with its own arg/res arrays */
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

/* the same kernel through the runtime's checked call */
struct Checked {
  const drm_model *m = nullptr;
  drm_data *wk = nullptr;
  int k = -1;
  std::vector<double *> out;
  int operator()(const double *q, const double *qd) {
    const double *in[2] = {q, qd};
    return drm_kernel_eval(m, wk, k, in, out.data());
  }
};

/* max |a - b| / max(max |b|, 1) */
double rel_err(const double *a, const double *b, size_t n) {
  double err = 0.0, scale = 1.0;
  for (size_t i = 0; i < n; ++i) {
    err = std::max(err, std::fabs(a[i] - b[i]));
    scale = std::max(scale, std::fabs(b[i]));
  }
  return err / scale;
}

/* a loop runs the timed call n times (inputs cycling with the loop index) and returns a fold */
typedef std::function<double(long)> Loop;

struct Timed {
  std::string label;
  Loop loop;
  long n = 1;
  std::vector<double> per; /* ns per call, one entry per repetition */
  Timed() = default;
  Timed(std::string l, Loop f) : label(std::move(l)), loop(std::move(f)) {}
  double median() const {
    std::vector<double> s(per);
    std::sort(s.begin(), s.end());
    size_t k = s.size();
    return k == 0 ? NAN : (k % 2 ? s[k / 2] : 0.5 * (s[k / 2 - 1] + s[k / 2]));
  }
  double min() const { return per.empty() ? NAN : *std::min_element(per.begin(), per.end()); }
};

/* bench_kernels.c's calibration: grow n until a loop takes ~1 ms or a tenth of the target */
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

void usage(FILE *f) {
  fprintf(f,
          "usage: bench_pinocchio MODEL --urdf FILE --points FILE [--reps N] [--ms T] [--tol X] [--check-only] [--tsv]\n"
          "       bench_pinocchio --list\n"
          "  points file: one line per named point, 'name link x y z' (generated/<MODEL>/manifest.json's points)\n"
          "models linked in:");
  for (const bench_model_entry *e = bench_pin_models; e->name != NULL; ++e) fprintf(f, " %s", e->name);
  fprintf(f, "\n");
}

bool read_points(const char *path, std::vector<Point> &pts) {
  std::ifstream in(path);
  if (!in) return false;
  std::string line;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#') continue;
    std::istringstream ls(line);
    Point p;
    if (!(ls >> p.name >> p.link >> p.offset[0] >> p.offset[1] >> p.offset[2])) return false;
    p.index = -1;
    p.fid = 0;
    pts.push_back(p);
  }
  return true;
}

}  // namespace

int main(int argc, char **argv) {
  const char *model_name = NULL, *urdf = NULL, *points_path = NULL;
  int reps = 15;
  double target_ms = 10.0, tol = 1e-9;
  bool check_only = false, tsv = false;
  for (int i = 1; i < argc; ++i) {
    if (strcmp(argv[i], "--list") == 0) {
      for (const bench_model_entry *e = bench_pin_models; e->name != NULL; ++e) printf("%s\n", e->name);
      return 0;
    } else if (strcmp(argv[i], "-h") == 0 || strcmp(argv[i], "--help") == 0) {
      usage(stdout);
      return 0;
    } else if (strcmp(argv[i], "--urdf") == 0 && i + 1 < argc) {
      urdf = argv[++i];
    } else if (strcmp(argv[i], "--points") == 0 && i + 1 < argc) {
      points_path = argv[++i];
    } else if (strcmp(argv[i], "--reps") == 0 && i + 1 < argc) {
      reps = atoi(argv[++i]);
    } else if (strcmp(argv[i], "--ms") == 0 && i + 1 < argc) {
      target_ms = atof(argv[++i]);
    } else if (strcmp(argv[i], "--tol") == 0 && i + 1 < argc) {
      tol = atof(argv[++i]);
    } else if (strcmp(argv[i], "--tsv") == 0) {
      tsv = true;
    } else if (strcmp(argv[i], "--check-only") == 0) {
      check_only = true;
    } else if (argv[i][0] != '-' && model_name == NULL) {
      model_name = argv[i];
    } else {
      usage(stderr);
      return 2;
    }
  }
  if (model_name == NULL || urdf == NULL || points_path == NULL || reps < 1 || !(target_ms > 0.0)) {
    usage(stderr);
    return 2;
  }
  const drm_model *mdl = NULL;
  for (const bench_model_entry *e = bench_pin_models; e->name != NULL; ++e)
    if (strcmp(e->name, model_name) == 0) mdl = e->get();
  if (mdl == NULL) {
    fprintf(stderr, "bench_pinocchio: model '%s' is not linked in\n", model_name);
    usage(stderr);
    return 2;
  }
  const int nv = mdl->nv;

  /* ---- Pinocchio's model of the URDF, with a frame per named point ---- */
  pinocchio::Model model;
  try {
    pinocchio::urdf::buildModel(std::string(urdf), model);
  } catch (const std::exception &ex) {
    fprintf(stderr, "bench_pinocchio: cannot load %s: %s\n", urdf, ex.what());
    return 1;
  }
  if (model.nq != nv || model.nv != nv || model.njoints != nv + 1) {
    fprintf(stderr, "bench_pinocchio: the URDF has nq %d, nv %d, %d joints; the model has nv %d\n", model.nq,
            model.nv, model.njoints - 1, nv);
    return 1;
  }
  for (int i = 0; i < nv; ++i)
    if (model.names[(size_t)i + 1] != mdl->joint_names[i] || model.idx_vs[(size_t)i + 1] != i) {
      fprintf(stderr, "bench_pinocchio: URDF joint %d is '%s', the model's q[%d] is '%s'\n", i + 1,
              model.names[(size_t)i + 1].c_str(), i, mdl->joint_names[i]);
      return 1;
    }
  std::vector<Point> pts;
  if (!read_points(points_path, pts) || pts.empty()) {
    fprintf(stderr, "bench_pinocchio: cannot read points from %s\n", points_path);
    return 1;
  }
  if ((int)pts.size() != mdl->npoints) {
    fprintf(stderr, "bench_pinocchio: %s lists %d points, the model has %d\n", points_path, (int)pts.size(),
            mdl->npoints);
    return 1;
  }
  for (Point &p : pts) {
    p.index = drm_find_point(mdl, p.name.c_str());
    if (p.index < 0 || !model.existFrame(p.link, pinocchio::BODY)) {
      fprintf(stderr, "bench_pinocchio: point '%s' (link '%s') is not in the model or the URDF\n", p.name.c_str(),
              p.link.c_str());
      return 1;
    }
    const pinocchio::FrameIndex body = model.getFrameId(p.link, pinocchio::BODY);
    const pinocchio::Frame &bf = model.frames[body];
    const pinocchio::SE3 off(Eigen::Matrix3d::Identity(), Eigen::Vector3d(p.offset[0], p.offset[1], p.offset[2]));
    p.fid = model.addFrame(
        pinocchio::Frame("pt_" + p.name, bf.parentJoint, body, bf.placement * off, pinocchio::OP_FRAME));
  }
  const int np = (int)pts.size();
  pinocchio::Model model0 = model; /* the same tree without gravity: nonLinearEffects gives h alone */
  model0.gravity.setZero();
  pinocchio::Data data(model), data0(model0);

  /* ---- configurations, as bench_kernels.c draws them ---- */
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

  /* ---- our kernels ---- */
  size_t ndata = drm_data_work_size(mdl);
  std::vector<double> wbuf(ndata ? ndata : 1);
  drm_data wk;
  if (ndata == 0 || drm_data_init(&wk, mdl, wbuf.data(), ndata) != DRM_OK) {
    fprintf(stderr, "bench_pinocchio: cannot set up the model's workspace\n");
    return 1;
  }
  const size_t NN = (size_t)nv * nv, J6 = 6 * (size_t)nv;
  std::vector<double> oM(NN), oh(nv), og(nv), oJ(J6 * np);           /* single kernels; J point by point */
  std::vector<double> dM(NN), dh(nv), dg(nv), dJ(J6 * np);           /* DYNAMICS: J 6 np x nv stacked */
  std::vector<double> aJ(J6 * np);                                    /* JACOBIANS: the same stacking */
  const int kM = drm_find_kernel(mdl, DRM_KERNEL_MASS_MATRIX, -1);
  const int kh = drm_find_kernel(mdl, DRM_KERNEL_BIAS, -1);
  const int kg = drm_find_kernel(mdl, DRM_KERNEL_GRAVITY, -1);
  const int kD = drm_find_kernel(mdl, DRM_KERNEL_DYNAMICS, -1);
  const int kJA = drm_find_kernel(mdl, DRM_KERNEL_JACOBIANS, -1);
  Direct cM, ch, cg, cD, cJA;
  Checked eJA{mdl, &wk, kJA, {aJ.data()}};
  std::vector<Direct> cJ((size_t)np);
  Checked eM{mdl, &wk, kM, {oM.data()}}, eh{mdl, &wk, kh, {oh.data()}}, eg{mdl, &wk, kg, {og.data()}},
      eD{mdl, &wk, kD, {dM.data(), dh.data(), dg.data(), dJ.data()}};
  std::vector<Checked> eJ((size_t)np);
  bool ok = cM.setup(mdl, &wk, kM, {oM.data()}) && ch.setup(mdl, &wk, kh, {oh.data()}) &&
            cg.setup(mdl, &wk, kg, {og.data()}) &&
            cD.setup(mdl, &wk, kD, {dM.data(), dh.data(), dg.data(), dJ.data()}) &&
            cJA.setup(mdl, &wk, kJA, {aJ.data()});
  for (int p = 0; p < np && ok; ++p) {
    const int k = drm_find_kernel(mdl, DRM_KERNEL_JACOBIAN, pts[p].index);
    ok = cJ[p].setup(mdl, &wk, k, {oJ.data() + J6 * p});
    eJ[p] = Checked{mdl, &wk, k, {oJ.data() + J6 * p}};
  }
  if (!ok) {
    fprintf(stderr, "bench_pinocchio: the model lacks M, h, g, J or DYNAMICS kernels\n");
    return 1;
  }

  /* ---- Pinocchio's outputs ---- */
  std::vector<pinocchio::Data::Matrix6x> PJ((size_t)np, pinocchio::Data::Matrix6x::Zero(6, nv));
  Eigen::VectorXd Ph(nv);
  auto frames = [&]() {
    for (int p = 0; p < np; ++p) pinocchio::getFrameJacobian(model, data, pts[p].fid, pinocchio::LOCAL_WORLD_ALIGNED, PJ[p]);
  };
  auto sym = [](Eigen::MatrixXd M) {  /* crba fills the upper triangle */
    M.triangularView<Eigen::StrictlyLower>() = M.transpose().triangularView<Eigen::StrictlyLower>();
    return M;
  };
  /* the Pinocchio calls timed as "combined": M, h, g and every point's J */
  auto comb_separate = [&](int j) {
    pinocchio::crba(model, data, Q[j]);
    pinocchio::nonLinearEffects(model, data, Q[j], V[j]);
    pinocchio::computeGeneralizedGravity(model, data, Q[j]);
    pinocchio::computeJointJacobians(model, data, Q[j]);
    frames();
    Ph.noalias() = data.nle - data.g;
  };
  auto comb_world = [&](int j) { /* crba's WORLD convention leaves data.oMi and data.J as computeJointJacobians does */
    pinocchio::crba(model, data, Q[j], pinocchio::Convention::WORLD);
    pinocchio::nonLinearEffects(model, data, Q[j], V[j]);
    pinocchio::computeGeneralizedGravity(model, data, Q[j]);
    frames();
    Ph.noalias() = data.nle - data.g;
  };
  auto comb_all_terms = [&](int j) {
    pinocchio::computeAllTerms(model, data, Q[j], V[j]);
    frames();
    Ph.noalias() = data.nle - data.g;
  };

  /* ---- the check ---- */
  printf("bench_pinocchio: model %s (nv %d, %d points) against Pinocchio %s on %s\n", mdl->name, nv, np,
         PINOCCHIO_VERSION, urdf);
  printf("  Pinocchio's C++ API: %s\n  Pinocchio flags: %s\n  generated C flags: %s\n", BENCH_PIN_MODE,
         BENCH_PIN_CXXFLAGS, BENCH_GEN_CFLAGS_STR);
  {
    enum { E_M, E_H, E_G, E_J, E_DM, E_DH, E_DG, E_DJ, E_MW, E_HNLE, E_CS, E_CW, E_CA, E_N };
    const char *what[E_N] = {
        "M   mass_matrix vs crba (upper triangle mirrored)",
        "h   bias vs nonLinearEffects, zero-gravity model",
        "g   gravity vs computeGeneralizedGravity",
        "J   every jac_<point> vs getFrameJacobian LWA",
        "M   dynamics kernel vs crba",
        "h   dynamics kernel vs nonLinearEffects, no gravity",
        "g   dynamics kernel vs computeGeneralizedGravity",
        "J   dynamics kernel (stacked) vs getFrameJacobian",
        "Pinocchio: crba WORLD vs crba LOCAL",
        "Pinocchio: nonLinearEffects - g vs zero-gravity nle",
        "Pinocchio combined: separate calls vs reference",
        "Pinocchio combined: crba WORLD + nle + g + frames",
        "Pinocchio combined: computeAllTerms + frames",
    };
    double err[E_N] = {0};
    std::vector<double> tmp(J6);
    for (int j = 0; j < NQ && ok; ++j) {
      const double *q = &qs[(size_t)j * nv], *qd = &qds[(size_t)j * nv];
      /* references: plain calls, one quantity each */
      const Eigen::MatrixXd M = sym(pinocchio::crba(model, data, Q[j]));
      const Eigen::VectorXd g = pinocchio::computeGeneralizedGravity(model, data, Q[j]);
      const Eigen::VectorXd h = pinocchio::nonLinearEffects(model0, data0, Q[j], V[j]);
      const Eigen::VectorXd hg = pinocchio::nonLinearEffects(model, data, Q[j], V[j]);
      pinocchio::computeJointJacobians(model, data, Q[j]);
      std::vector<pinocchio::Data::Matrix6x> J((size_t)np);
      for (int p = 0; p < np; ++p) {
        J[p] = pinocchio::Data::Matrix6x::Zero(6, nv);
        pinocchio::getFrameJacobian(model, data, pts[p].fid, pinocchio::LOCAL_WORLD_ALIGNED, J[p]);
      }
      /* ours */
      ok = cM(q, qd) == 0 && ch(q, qd) == 0 && cg(q, qd) == 0 && cD(q, qd) == 0 && cJA(q, qd) == 0;
      for (int p = 0; p < np && ok; ++p) ok = cJ[p](q, qd) == 0;
      if (!ok) break;
      /* the JACOBIANS kernel stacks like DYNAMICS, which is checked against Pinocchio below */
      if (rel_err(aJ.data(), dJ.data(), (size_t)(J6 * np)) > tol) {
        fprintf(stderr, "bench_pinocchio: the jacobians kernel differs from the dynamics kernel's J\n");
        return 1;
      }
      err[E_M] = std::max(err[E_M], rel_err(oM.data(), M.data(), NN));
      err[E_H] = std::max(err[E_H], rel_err(oh.data(), h.data(), nv));
      err[E_G] = std::max(err[E_G], rel_err(og.data(), g.data(), nv));
      err[E_DM] = std::max(err[E_DM], rel_err(dM.data(), M.data(), NN));
      err[E_DH] = std::max(err[E_DH], rel_err(dh.data(), h.data(), nv));
      err[E_DG] = std::max(err[E_DG], rel_err(dg.data(), g.data(), nv));
      for (int p = 0; p < np; ++p) {
        const int ip = pts[p].index; /* the DYNAMICS kernel stacks the points in table order */
        err[E_J] = std::max(err[E_J], rel_err(oJ.data() + J6 * p, J[p].data(), J6));
        for (int c = 0; c < nv; ++c)
          for (int r = 0; r < 6; ++r) tmp[(size_t)c * 6 + r] = dJ[(size_t)c * 6 * np + 6 * (size_t)ip + r];
        err[E_DJ] = std::max(err[E_DJ], rel_err(tmp.data(), J[p].data(), J6));
      }
      /* Pinocchio's variants against the plain calls */
      const Eigen::MatrixXd MW = sym(pinocchio::crba(model, data, Q[j], pinocchio::Convention::WORLD));
      err[E_MW] = std::max(err[E_MW], rel_err(MW.data(), M.data(), NN));
      const Eigen::VectorXd hh = hg - g;
      err[E_HNLE] = std::max(err[E_HNLE], rel_err(hh.data(), h.data(), nv));
      const int combo[3] = {E_CS, E_CW, E_CA};
      for (int v = 0; v < 3; ++v) {
        pinocchio::Data fresh(model); /* nothing left over from an earlier call */
        std::swap(data, fresh);
        for (int p = 0; p < np; ++p) PJ[p].setZero();
        if (v == 0) comb_separate(j);
        if (v == 1) comb_world(j);
        if (v == 2) comb_all_terms(j);
        const Eigen::MatrixXd Mc = sym(data.M);
        double e = std::max(rel_err(Mc.data(), M.data(), NN), rel_err(Ph.data(), h.data(), nv));
        e = std::max(e, rel_err(data.g.data(), g.data(), nv));
        for (int p = 0; p < np; ++p) e = std::max(e, rel_err(PJ[p].data(), J[p].data(), J6));
        err[combo[v]] = std::max(err[combo[v]], e);
      }
    }
    if (!ok) {
      fprintf(stderr, "bench_pinocchio: a generated kernel failed during the check\n");
      return 1;
    }
    printf("\n  check at %d configurations: max |a - b| / max(max |b|, 1), tolerance %g\n", NQ, tol);
    bool pass = true;
    for (int e = 0; e < E_N; ++e) {
      const bool bad = !(err[e] <= tol);
      pass = pass && !bad;
      printf("  %-52s %10.2e%s\n", what[e], err[e], bad ? "  FAIL" : "");
    }
    if (!pass) {
      printf("bench_pinocchio: the generated kernels and Pinocchio disagree beyond %g\n", tol);
      return 1;
    }
    if (check_only) return 0;
  }

  /* ---- the timed loops ---- */
  const double *QS = qs.data(), *QDS = qds.data();
#define OURS_LOOP(call, out)                                                    \
  [&, QS, QDS](long n) {                                                        \
    double acc = 0.0;                                                           \
    for (long i = 0; i < n; ++i) {                                              \
      const int j = (int)(i % NQ);                                              \
      if ((call)(QS + (size_t)j * nv, QDS + (size_t)j * nv) != 0) bench_failed = 1; \
      acc += (out)[j % 2];                                                      \
    }                                                                           \
    return acc;                                                                 \
  }
#define PIN_LOOP(body, out)                       \
  [&](long n) {                                   \
    double acc = 0.0;                             \
    for (long i = 0; i < n; ++i) {                \
      const int j = (int)(i % NQ);                \
      body;                                       \
      acc += (out)[j % 2];                        \
    }                                             \
    return acc;                                   \
  }
  auto hg_direct = [&](const double *q, const double *qd) { return ch(q, qd) | cg(q, qd); };
  /* what a controller's cycle costs without the combined kernel: its four parts one after another
   * at each configuration (each part timed in its own loop keeps only its own code in the
   * instruction cache, which a cycle that calls all four does not) */
  auto parts_direct = [&](const double *q, const double *qd) { return cM(q, qd) | ch(q, qd) | cg(q, qd) | cJA(q, qd); };

  /* rows of the table: our kernel(s), and Pinocchio's ways to the same quantities (the fastest counts) */
  struct Row {
    std::string quantity, ours_what;
    Timed ours, ours_eval;
    std::vector<Timed> pin;
    bool goal_ratio; /* at most 0.3x Pinocchio */
    bool goal_abs;   /* at most 800 ns, and below the parts called in sequence */
  };
  std::vector<Row> rows;
  char lbl[160];
  {
    Row r;
    r.quantity = "M";
    r.ours_what = "mass_matrix";
    r.ours = Timed{"mass_matrix", OURS_LOOP(cM, oM)};
    r.ours_eval = Timed{"mass_matrix (drm_kernel_eval)", OURS_LOOP(eM, oM)};
    r.pin.push_back(Timed{"crba (LOCAL convention; upper triangle)", PIN_LOOP(pinocchio::crba(model, data, Q[j]), data.M.data())});
    r.pin.push_back(Timed{"crba (WORLD convention; upper triangle)",
                          PIN_LOOP(pinocchio::crba(model, data, Q[j], pinocchio::Convention::WORLD), data.M.data())});
    r.goal_ratio = true;
    r.goal_abs = false;
    rows.push_back(r);
  }
  {
    Row r;
    r.quantity = "h";
    r.ours_what = "bias";
    r.ours = Timed{"bias", OURS_LOOP(ch, oh)};
    r.ours_eval = Timed{"bias (drm_kernel_eval)", OURS_LOOP(eh, oh)};
    r.pin.push_back(Timed{"nonLinearEffects, zero-gravity model (= h)",
                          PIN_LOOP(pinocchio::nonLinearEffects(model0, data0, Q[j], V[j]), data0.nle.data())});
    r.pin.push_back(Timed{"nonLinearEffects - computeGeneralizedGravity",
                          PIN_LOOP(pinocchio::nonLinearEffects(model, data, Q[j], V[j]);
                                   pinocchio::computeGeneralizedGravity(model, data, Q[j]);
                                   Ph.noalias() = data.nle - data.g, Ph.data())});
    r.goal_ratio = true;
    r.goal_abs = false;
    rows.push_back(r);
  }
  {
    Row r;
    r.quantity = "g";
    r.ours_what = "gravity";
    r.ours = Timed{"gravity", OURS_LOOP(cg, og)};
    r.ours_eval = Timed{"gravity (drm_kernel_eval)", OURS_LOOP(eg, og)};
    r.pin.push_back(Timed{"computeGeneralizedGravity",
                          PIN_LOOP(pinocchio::computeGeneralizedGravity(model, data, Q[j]), data.g.data())});
    r.goal_ratio = true;
    r.goal_abs = false;
    rows.push_back(r);
  }
  {
    Row r;
    r.quantity = "h+g";
    r.ours_what = "bias + gravity";
    r.ours = Timed{"bias + gravity", OURS_LOOP(hg_direct, og)};
    r.ours_eval = Timed{"", Loop()};
    r.pin.push_back(Timed{"nonLinearEffects (h + g)",
                          PIN_LOOP(pinocchio::nonLinearEffects(model, data, Q[j], V[j]), data.nle.data())});
    r.goal_ratio = false; /* information: our kernels give h and g apart */
    r.goal_abs = false;
    rows.push_back(r);
  }
  {
    Row r;
    r.quantity = "all J";
    snprintf(lbl, sizeof lbl, "jacobians (%d points, one call)", np);
    r.ours_what = lbl;
    r.ours = Timed{lbl, OURS_LOOP(cJA, aJ)};
    r.ours_eval = Timed{"jacobians (drm_kernel_eval)", OURS_LOOP(eJA, aJ)};
    snprintf(lbl, sizeof lbl, "computeJointJacobians + %d getFrameJacobian LWA", np);
    r.pin.push_back(Timed{lbl, PIN_LOOP(pinocchio::computeJointJacobians(model, data, Q[j]); frames(),
                                        PJ[np - 1].data())});
    r.goal_ratio = true;
    r.goal_abs = false;
    rows.push_back(r);
  }
  {
    Row r;
    r.quantity = "parts";
    r.ours_what = "M, h, g, all J in sequence";
    r.ours = Timed{"mass_matrix, bias, gravity, jacobians one after another", OURS_LOOP(parts_direct, aJ)};
    r.ours_eval = Timed{"", Loop()};
    snprintf(lbl, sizeof lbl, "crba + nle + g + computeJointJacobians + %d frames", np);
    r.pin.push_back(Timed{lbl, PIN_LOOP(comb_separate(j), PJ[np - 1].data())});
    r.goal_ratio = false; /* information: what "combined" is compared with */
    r.goal_abs = false;
    rows.push_back(r);
  }
  {
    Row r;
    r.quantity = "combined";
    r.ours_what = "dynamics (M, h, g, all J)";
    r.ours = Timed{"dynamics", OURS_LOOP(cD, dJ)};
    r.ours_eval = Timed{"dynamics (drm_kernel_eval)", OURS_LOOP(eD, dJ)};
    snprintf(lbl, sizeof lbl, "crba + nle + g + computeJointJacobians + %d frames", np);
    r.pin.push_back(Timed{lbl, PIN_LOOP(comb_separate(j), PJ[np - 1].data())});
    snprintf(lbl, sizeof lbl, "crba WORLD (gives J) + nle + g + %d frames", np);
    r.pin.push_back(Timed{lbl, PIN_LOOP(comb_world(j), PJ[np - 1].data())});
    snprintf(lbl, sizeof lbl, "computeAllTerms + %d frames", np);
    r.pin.push_back(Timed{lbl, PIN_LOOP(comb_all_terms(j), PJ[np - 1].data())});
    r.goal_ratio = false;
    r.goal_abs = true;
    rows.push_back(r);
  }
#undef OURS_LOOP
#undef PIN_LOOP

  /* calibrate every loop, then interleave the repetitions */
  std::vector<Timed *> all;
  for (Row &r : rows) {
    all.push_back(&r.ours);
    for (Timed &t : r.pin) all.push_back(&t);
    if (r.ours_eval.loop) all.push_back(&r.ours_eval);
  }
  const double T = target_ms * 1e6;
  for (Timed *t : all) calibrate(*t, T);
  for (int rep = 0; rep < reps; ++rep) {
    if (rep % 2 == 0)
      for (size_t i = 0; i < all.size(); ++i) run_once(*all[i]);
    else
      for (size_t i = all.size(); i-- > 0;) run_once(*all[i]);
  }
  if (bench_failed) {
    fprintf(stderr, "bench_pinocchio: a generated kernel failed in a timed loop\n");
    return 1;
  }

  printf("\n  ns per call: median (min) of %d interleaved reps of ~%g ms loops; inputs cycle over %d configurations\n",
         reps, target_ms, NQ);
  printf("  ours = the CasADi function through the table's pointer; Pinocchio = the fastest of its ways listed below\n\n");
  printf("  %-9s %-27s %10s %10s %8s  %-18s %-5s %s\n", "quantity", "ours", "ours ns", "Pin. ns", "ratio", "goal", "met?",
         "Pinocchio (fastest way)");
  bool all_met = true;
  for (const Row &r : rows) {
    size_t best = 0;
    for (size_t i = 1; i < r.pin.size(); ++i)
      if (r.pin[i].median() < r.pin[best].median()) best = i;
    const double o = r.ours.median(), p = r.pin[best].median(), ratio = o / p;
    std::string goal = "(information)", met = "";
    if (r.goal_ratio) {
      goal = "<= 0.3x Pin.";
      met = ratio <= 0.3 ? "yes" : "no";
      all_met = all_met && ratio <= 0.3;
    } else if (r.goal_abs) {
      double parts = 0.0;
      for (const Row &x : rows)
        if (x.quantity == "parts") parts = x.ours.median();
      const bool ok = o <= 800.0 && o < parts;
      goal = "<= 800 ns, < parts";
      met = ok ? "yes" : "no";
      all_met = all_met && ok;
    }
    printf("  %-9s %-27s %10.1f %10.1f %8.3f  %-18s %-5s %s\n", r.quantity.c_str(), r.ours_what.c_str(), o, p, ratio,
           goal.c_str(), met.c_str(), r.pin[best].label.c_str());
  }
  printf("\n  every loop, ns per call:%62s %10s\n", "median", "min");
  for (const Row &r : rows) {
    printf("  %-9s ours  %-52s %10.1f %10.1f\n", r.quantity.c_str(), r.ours.label.c_str(), r.ours.median(), r.ours.min());
    if (r.ours_eval.loop)
      printf("  %-9s ours  %-52s %10.1f %10.1f\n", "", r.ours_eval.label.c_str(), r.ours_eval.median(),
             r.ours_eval.min());
    for (const Timed &t : r.pin)
      printf("  %-9s Pin.  %-52s %10.1f %10.1f\n", "", t.label.c_str(), t.median(), t.min());
  }
  printf("  (sink %g)\n", bench_sink);
  /* --tsv: one line per row for bench_scaling.py: model, nv, points, quantity, ours, Pinocchio's
   * fastest, ours through drm_kernel_eval (0 if not timed), each a median in ns */
  for (const Row &r : rows) {
    if (!tsv) break;
    double p = r.pin[0].median();
    for (const Timed &t : r.pin) p = std::min(p, t.median());
    printf("tsv\t%s\t%d\t%d\t%s\t%.1f\t%.1f\t%.1f\n", mdl->name, nv, np, r.quantity.c_str(), r.ours.median(), p,
           r.ours_eval.loop ? r.ours_eval.median() : 0.0);
  }
  printf("\n  goals (each of M, h, g, all J at most 0.3x Pinocchio; combined at most 800 ns and below its parts in "
         "sequence): %s\n",
         all_met ? "met" : "NOT met");
  return 0;
}
#endif /* BENCH_PIN_REGISTRY */
