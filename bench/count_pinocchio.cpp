/* count_pinocchio.cpp: the calls bench_pinocchio times (M, h, g, all J, the combined call; ours and
 * every one of Pinocchio's ways), each as its own loop function, for bench/count_kernels.py to run
 * under valgrind's callgrind: a loop function's inclusive counts over its N calls are N calls'
 * instructions and simulated cache misses, the set-up (URDF parsing, allocation, the check) left out.
 *
 *   count_pinocchio MODEL --urdf FILE --points FILE --calls N [--only LOOP[,LOOP...]]
 *   count_pinocchio MODEL --urdf FILE --points FILE --list
 *
 * MODEL, FILE and the points are bench_pinocchio's (one model of the registry linked in). First a
 * check at one configuration: M, h, g and the stacked J of our kernels against Pinocchio's (exit 1
 * past 1e-9, relative as bench_pinocchio's). Then each loop, N calls, the inputs cycling over the 16
 * configurations bench_pinocchio draws (N a multiple of 16 gives every configuration the same number
 * of calls: libm's sin and cos take a number of instructions that depends on their argument).
 * --list prints one line per loop: "loop FUNCTION QUANTITY SIDE LABEL" (SIDE ours or pin), the
 * function being the symbol callgrind counts under. The loop functions are extern "C", never
 * inlined and called through a table, so that each has one plain symbol.
 *
 * Compiled with Pinocchio's flags (bench.mk's BENCH_PIN_CXXFLAGS: the algorithms from the headers,
 * as bench_pinocchio), linked with bench_pinocchio.cpp's registry object (-DBENCH_PIN_REGISTRY). */
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "drm_model.h"

#include "pinocchio/parsers/urdf.hpp"

#include "pinocchio/algorithm/compute-all-terms.hpp"
#include "pinocchio/algorithm/crba.hpp"
#include "pinocchio/algorithm/frames.hpp"
#include "pinocchio/algorithm/jacobian.hpp"
#include "pinocchio/algorithm/rnea.hpp"

struct bench_model_entry {
  const char *name;
  const drm_model *(*get)(void);
};
extern "C" const bench_model_entry bench_pin_models[];

namespace {

const int NQ = 16;

double uniform(unsigned long *state, double lo, double hi) {
  *state = *state * 6364136223846793005UL + 1442695040888963407UL;
  return lo + (hi - lo) * (double)((*state >> 11) & ((1UL << 53) - 1)) / 9007199254740992.0;
}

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

double rel_err(const double *a, const double *b, size_t n) {
  double err = 0.0, scale = 1.0;
  for (size_t i = 0; i < n; ++i) {
    err = std::max(err, std::fabs(a[i] - b[i]));
    scale = std::max(scale, std::fabs(b[i]));
  }
  return err / scale;
}

/* everything the loops use, set up by main */
struct Ctx {
  int nv = 0, np = 0;
  const double *qs = nullptr, *qds = nullptr;
  Direct cM, ch, cg, cJA, cD;
  double *oM = nullptr, *oh = nullptr, *og = nullptr, *aJ = nullptr, *dJ = nullptr;
  pinocchio::Model *model = nullptr, *model0 = nullptr;
  pinocchio::Data *data = nullptr, *data0 = nullptr;
  std::vector<Eigen::VectorXd> Q, V;
  std::vector<pinocchio::FrameIndex> fid;
  std::vector<pinocchio::Data::Matrix6x> PJ;
  Eigen::VectorXd Ph;
  int failed = 0;
};
Ctx C;

void frames() {
  for (int p = 0; p < C.np; ++p)
    pinocchio::getFrameJacobian(*C.model, *C.data, C.fid[p], pinocchio::LOCAL_WORLD_ALIGNED, C.PJ[p]);
}

}  // namespace

#define OURS_LOOP(fn, call, out)                                                                 \
  extern "C" __attribute__((noinline)) double fn(long n) {                                      \
    double acc = 0.0;                                                                            \
    for (long i = 0; i < n; ++i) {                                                               \
      const size_t j = (size_t)(i % NQ) * (size_t)C.nv;                                          \
      if (C.call(C.qs + j, C.qds + j) != 0) C.failed = 1;                                        \
      acc += C.out[i % 2];                                                                       \
    }                                                                                            \
    return acc;                                                                                  \
  }
#define PIN_LOOP(fn, body, out)                                                                  \
  extern "C" __attribute__((noinline)) double fn(long n) {                                      \
    pinocchio::Model &model = *C.model, &model0 = *C.model0;                                     \
    pinocchio::Data &data = *C.data, &data0 = *C.data0;                                          \
    (void)model;                                                                                 \
    (void)model0;                                                                                \
    (void)data;                                                                                  \
    (void)data0;                                                                                 \
    double acc = 0.0;                                                                            \
    for (long i = 0; i < n; ++i) {                                                               \
      const Eigen::VectorXd &q = C.Q[(size_t)(i % NQ)], &v = C.V[(size_t)(i % NQ)];              \
      (void)v;                                                                                   \
      body;                                                                                      \
      acc += (out)[i % 2];                                                                       \
    }                                                                                            \
    return acc;                                                                                  \
  }

OURS_LOOP(cnt_ours_M, cM, oM)
OURS_LOOP(cnt_ours_h, ch, oh)
OURS_LOOP(cnt_ours_g, cg, og)
OURS_LOOP(cnt_ours_allJ, cJA, aJ)
OURS_LOOP(cnt_ours_combined, cD, dJ)
PIN_LOOP(cnt_pin_M_crba_local, pinocchio::crba(model, data, q), data.M.data())
PIN_LOOP(cnt_pin_M_crba_world, pinocchio::crba(model, data, q, pinocchio::Convention::WORLD), data.M.data())
PIN_LOOP(cnt_pin_h_nle0, pinocchio::nonLinearEffects(model0, data0, q, v), data0.nle.data())
PIN_LOOP(cnt_pin_h_nle_minus_g, pinocchio::nonLinearEffects(model, data, q, v);
         pinocchio::computeGeneralizedGravity(model, data, q); C.Ph.noalias() = data.nle - data.g, C.Ph.data())
PIN_LOOP(cnt_pin_g_gravity, pinocchio::computeGeneralizedGravity(model, data, q), data.g.data())
PIN_LOOP(cnt_pin_allJ_jacobians_frames, pinocchio::computeJointJacobians(model, data, q); frames(),
         C.PJ[(size_t)C.np - 1].data())
PIN_LOOP(cnt_pin_combined_separate, pinocchio::crba(model, data, q); pinocchio::nonLinearEffects(model, data, q, v);
         pinocchio::computeGeneralizedGravity(model, data, q); pinocchio::computeJointJacobians(model, data, q);
         frames(); C.Ph.noalias() = data.nle - data.g, C.PJ[(size_t)C.np - 1].data())
PIN_LOOP(cnt_pin_combined_world, pinocchio::crba(model, data, q, pinocchio::Convention::WORLD);
         pinocchio::nonLinearEffects(model, data, q, v); pinocchio::computeGeneralizedGravity(model, data, q);
         frames(); C.Ph.noalias() = data.nle - data.g, C.PJ[(size_t)C.np - 1].data())
PIN_LOOP(cnt_pin_combined_allterms, pinocchio::computeAllTerms(model, data, q, v); frames();
         C.Ph.noalias() = data.nle - data.g, C.PJ[(size_t)C.np - 1].data())

namespace {

struct Loop {
  const char *fn, *quantity, *side, *label;
  double (*run)(long);
};
#define L(fn, q, s, label) {#fn, q, s, label, fn}
const Loop LOOPS[] = {
    L(cnt_ours_M, "M", "ours", "mass_matrix"),
    L(cnt_ours_h, "h", "ours", "bias"),
    L(cnt_ours_g, "g", "ours", "gravity"),
    L(cnt_ours_allJ, "all J", "ours", "jacobians"),
    L(cnt_ours_combined, "combined", "ours", "dynamics"),
    L(cnt_pin_M_crba_local, "M", "pin", "crba LOCAL"),
    L(cnt_pin_M_crba_world, "M", "pin", "crba WORLD"),
    L(cnt_pin_h_nle0, "h", "pin", "nonLinearEffects, zero-gravity model"),
    L(cnt_pin_h_nle_minus_g, "h", "pin", "nonLinearEffects - computeGeneralizedGravity"),
    L(cnt_pin_g_gravity, "g", "pin", "computeGeneralizedGravity"),
    L(cnt_pin_allJ_jacobians_frames, "all J", "pin", "computeJointJacobians + getFrameJacobian per point"),
    L(cnt_pin_combined_separate, "combined", "pin", "crba + nle + g + computeJointJacobians + frames"),
    L(cnt_pin_combined_world, "combined", "pin", "crba WORLD + nle + g + frames"),
    L(cnt_pin_combined_allterms, "combined", "pin", "computeAllTerms + frames"),
};
#undef L

bool read_points(const char *path, std::vector<std::pair<std::string, std::string>> &pts,
                 std::vector<Eigen::Vector3d> &off) {
  std::ifstream in(path);
  if (!in) return false;
  std::string line;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#') continue;
    std::istringstream ls(line);
    std::string name, link;
    double x, y, z;
    if (!(ls >> name >> link >> x >> y >> z)) return false;
    pts.emplace_back(name, link);
    off.emplace_back(x, y, z);
  }
  return true;
}

int usage() {
  fprintf(stderr, "usage: count_pinocchio MODEL --urdf FILE --points FILE (--calls N [--only LOOP,...] | --list)\n");
  return 2;
}

}  // namespace

int main(int argc, char **argv) {
  const char *model_name = NULL, *urdf = NULL, *points_path = NULL, *only = NULL;
  long calls = -1;
  bool list = false;
  for (int i = 1; i < argc; ++i) {
    if (strcmp(argv[i], "--urdf") == 0 && i + 1 < argc) urdf = argv[++i];
    else if (strcmp(argv[i], "--points") == 0 && i + 1 < argc) points_path = argv[++i];
    else if (strcmp(argv[i], "--calls") == 0 && i + 1 < argc) calls = atol(argv[++i]);
    else if (strcmp(argv[i], "--only") == 0 && i + 1 < argc) only = argv[++i];
    else if (strcmp(argv[i], "--list") == 0) list = true;
    else if (argv[i][0] != '-' && model_name == NULL) model_name = argv[i];
    else return usage();
  }
  if (list) {
    for (const Loop &l : LOOPS) printf("loop\t%s\t%s\t%s\t%s\n", l.fn, l.quantity, l.side, l.label);
    return 0;
  }
  if (model_name == NULL || urdf == NULL || points_path == NULL || calls < 0) return usage();
  const drm_model *mdl = NULL;
  for (const bench_model_entry *e = bench_pin_models; e->name != NULL; ++e)
    if (strcmp(e->name, model_name) == 0) mdl = e->get();
  if (mdl == NULL) {
    fprintf(stderr, "count_pinocchio: model '%s' is not linked in\n", model_name);
    return 2;
  }
  const int nv = mdl->nv;
  pinocchio::Model model;
  try {
    pinocchio::urdf::buildModel(std::string(urdf), model);
  } catch (const std::exception &ex) {
    fprintf(stderr, "count_pinocchio: cannot load %s: %s\n", urdf, ex.what());
    return 1;
  }
  if (model.nq != nv || model.nv != nv) {
    fprintf(stderr, "count_pinocchio: the URDF has nv %d, the model %d\n", model.nv, nv);
    return 1;
  }
  std::vector<std::pair<std::string, std::string>> pts;
  std::vector<Eigen::Vector3d> offs;
  if (!read_points(points_path, pts, offs) || (int)pts.size() != mdl->npoints || pts.empty()) {
    fprintf(stderr, "count_pinocchio: cannot read the model's %d points from %s\n", mdl->npoints, points_path);
    return 1;
  }
  const int np = (int)pts.size();
  std::vector<int> pidx((size_t)np);
  C.fid.resize((size_t)np);
  for (int p = 0; p < np; ++p) {
    pidx[p] = drm_find_point(mdl, pts[p].first.c_str());
    if (pidx[p] < 0 || !model.existFrame(pts[p].second, pinocchio::BODY)) {
      fprintf(stderr, "count_pinocchio: point '%s' is not in the model or the URDF\n", pts[p].first.c_str());
      return 1;
    }
    const pinocchio::FrameIndex body = model.getFrameId(pts[p].second, pinocchio::BODY);
    const pinocchio::Frame &bf = model.frames[body];
    const pinocchio::SE3 off(Eigen::Matrix3d::Identity(), offs[p]);
    C.fid[p] = model.addFrame(
        pinocchio::Frame("pt_" + pts[p].first, bf.parentJoint, body, bf.placement * off, pinocchio::OP_FRAME));
  }
  pinocchio::Model model0 = model;
  model0.gravity.setZero();
  pinocchio::Data data(model), data0(model0);
  C.model = &model;
  C.model0 = &model0;
  C.data = &data;
  C.data0 = &data0;
  C.nv = nv;
  C.np = np;

  std::vector<double> qs((size_t)NQ * nv), qds((size_t)NQ * nv);
  unsigned long rng = 12345UL;
  for (size_t i = 0; i < qs.size(); ++i) {
    qs[i] = uniform(&rng, -1.5, 1.5);
    qds[i] = uniform(&rng, -1.0, 1.0);
  }
  C.qs = qs.data();
  C.qds = qds.data();
  C.Q.resize(NQ);
  C.V.resize(NQ);
  for (int j = 0; j < NQ; ++j) {
    C.Q[j] = Eigen::Map<const Eigen::VectorXd>(&qs[(size_t)j * nv], nv);
    C.V[j] = Eigen::Map<const Eigen::VectorXd>(&qds[(size_t)j * nv], nv);
  }
  C.PJ.assign((size_t)np, pinocchio::Data::Matrix6x::Zero(6, nv));
  C.Ph.resize(nv);

  size_t ndata = drm_data_work_size(mdl);
  std::vector<double> wbuf(ndata ? ndata : 1);
  drm_data wk;
  if (ndata == 0 || drm_data_init(&wk, mdl, wbuf.data(), ndata) != DRM_OK) {
    fprintf(stderr, "count_pinocchio: cannot set up the model's workspace\n");
    return 1;
  }
  const size_t NN = (size_t)nv * nv, J6 = 6 * (size_t)nv;
  std::vector<double> oM(NN), oh(nv), og(nv), aJ(J6 * np), dM(NN), dh(nv), dg(nv), dJ(J6 * np);
  C.oM = oM.data();
  C.oh = oh.data();
  C.og = og.data();
  C.aJ = aJ.data();
  C.dJ = dJ.data();
  if (!(C.cM.setup(mdl, &wk, drm_find_kernel(mdl, DRM_KERNEL_MASS_MATRIX, -1), {oM.data()}) &&
        C.ch.setup(mdl, &wk, drm_find_kernel(mdl, DRM_KERNEL_BIAS, -1), {oh.data()}) &&
        C.cg.setup(mdl, &wk, drm_find_kernel(mdl, DRM_KERNEL_GRAVITY, -1), {og.data()}) &&
        C.cJA.setup(mdl, &wk, drm_find_kernel(mdl, DRM_KERNEL_JACOBIANS, -1), {aJ.data()}) &&
        C.cD.setup(mdl, &wk, drm_find_kernel(mdl, DRM_KERNEL_DYNAMICS, -1),
                   {dM.data(), dh.data(), dg.data(), dJ.data()}))) {
    fprintf(stderr, "count_pinocchio: the model lacks M, h, g, JACOBIANS or DYNAMICS kernels\n");
    return 1;
  }

  /* the check, at the first configuration: what is counted computes the same quantities */
  {
    const double tol = 1e-9;
    Eigen::MatrixXd M = pinocchio::crba(model, data, C.Q[0]);
    M.triangularView<Eigen::StrictlyLower>() = M.transpose().triangularView<Eigen::StrictlyLower>();
    const Eigen::VectorXd g = pinocchio::computeGeneralizedGravity(model, data, C.Q[0]);
    const Eigen::VectorXd h = pinocchio::nonLinearEffects(model0, data0, C.Q[0], C.V[0]);
    pinocchio::computeJointJacobians(model, data, C.Q[0]);
    frames();
    if (C.cM(C.qs, C.qds) || C.ch(C.qs, C.qds) || C.cg(C.qs, C.qds) || C.cJA(C.qs, C.qds) || C.cD(C.qs, C.qds)) {
      fprintf(stderr, "count_pinocchio: a generated kernel failed\n");
      return 1;
    }
    double e = std::max({rel_err(oM.data(), M.data(), NN), rel_err(oh.data(), h.data(), nv),
                         rel_err(og.data(), g.data(), nv), rel_err(dM.data(), M.data(), NN),
                         rel_err(dh.data(), h.data(), nv), rel_err(dg.data(), g.data(), nv),
                         rel_err(aJ.data(), dJ.data(), J6 * np)});
    std::vector<double> tmp(J6);
    for (int p = 0; p < np; ++p) {
      for (int c = 0; c < nv; ++c)
        for (int r = 0; r < 6; ++r) tmp[(size_t)c * 6 + r] = aJ[(size_t)c * 6 * np + 6 * (size_t)pidx[p] + r];
      e = std::max(e, rel_err(tmp.data(), C.PJ[p].data(), J6));
    }
    printf("count_pinocchio: %s, nv %d, %d points: ours against Pinocchio %s at one configuration: %.2e\n",
           mdl->name, nv, np, PINOCCHIO_VERSION, e);
    if (!(e <= tol)) {
      fprintf(stderr, "count_pinocchio: the kernels and Pinocchio disagree beyond %g\n", tol);
      return 1;
    }
  }

  double sink = 0.0;
  for (const Loop &l : LOOPS) {
    if (only != NULL) {
      const std::string o = std::string(",") + only + ",", f = std::string(",") + l.fn + ",";
      if (o.find(f) == std::string::npos) continue;
    }
    sink += l.run(calls);
  }
  if (C.failed) {
    fprintf(stderr, "count_pinocchio: a generated kernel failed in a loop\n");
    return 1;
  }
  printf("count_pinocchio: %ld calls per loop (sink %g)\n", calls, sink);
  return 0;
}
