/* cxx_consumer.cpp: the library from C++, to show a C++ program can include its headers (they
 * carry extern "C" guards, so no wrapping is needed) and link it, shared or static.
 *
 * For the paper's 4-link arm (drm_model_manipulator) at the posture q2 = q4 = 60 deg of its
 * family (q in rad), it evaluates the mass matrix M (4 x 4, [kg m^2]) and link 2's DRMM (tip2,
 * x y) under the hand task (tip4, x y), and prints
 *   M[0][0] = <value> kg m^2
 *   DRMM(tip2 | tip4) = <value> (rank <r>)
 * All memory is the caller's: std::vector here, sized from the library's queries.
 *
 *   c++ -std=c++11 -O2 cxx_consumer.cpp -I$PREFIX/include $PREFIX/lib/libdrmkernels.a -lm
 * or through CMake (examples/CMakeLists.txt): target_link_libraries(app DrmKernels::drmkernels) */
#include <cstdio>
#include <vector>

/* the umbrella, every header of the library (the walker and the tree loops too, unused here):
 * to show all of them are C++-clean */
#include <drmkernels/drm.h>
#include <drmkernels/manipulator_model.h>

namespace {

const drm_model *const model = &drm_model_manipulator;

int fail(const char *what, int st) {
  std::fprintf(stderr, "cxx_consumer: %s: %s (status %d)\n", what, drm_status_message(st), st);
  return 1;
}

/* the x y rows of the point's 6 x nv Jacobian F into J (2 x nv), both column-major */
void xy_rows(int nv, const std::vector<double> &F, std::vector<double> &J) {
  for (int j = 0; j < nv; ++j) {
    J[2 * j] = F[6 * j];
    J[2 * j + 1] = F[6 * j + 1];
  }
}

}  // namespace

int main() {
  const int nv = model->nv;
  const double deg = 3.14159265358979323846 / 180.0;
  const double q[4] = {-30.0 * deg, 60.0 * deg, -60.0 * deg, 60.0 * deg};
  if (nv != 4) return fail("the arm has 4 coordinates", DRM_ERR_DIM);

  const int tip2 = drm_find_point(model, "tip2"), tip4 = drm_find_point(model, "tip4");
  if (tip2 < 0 || tip4 < 0) return fail("points tip2 and tip4", tip2 < 0 ? tip2 : tip4);
  const int kM = drm_find_kernel(model, DRM_KERNEL_MASS_MATRIX, -1);
  const int kJ2 = drm_find_kernel(model, DRM_KERNEL_JACOBIAN, tip2);
  const int kJ4 = drm_find_kernel(model, DRM_KERNEL_JACOBIAN, tip4);
  if (kM < 0 || kJ2 < 0 || kJ4 < 0) return fail("kernels", DRM_ERR_NOT_FOUND);

  std::vector<double> buf(drm_data_work_size(model));
  drm_data wk;
  int st = drm_data_init(&wk, model, buf.data(), buf.size());
  if (st != DRM_OK) return fail("drm_data_init", st);

  std::vector<double> M(nv * nv), F(6 * nv), J2(2 * nv), J4(2 * nv), A(2 * nv), s(2);
  const double *in[1] = {q};
  double *out[1] = {M.data()};
  if ((st = drm_kernel_eval(model, &wk, kM, in, out)) != DRM_OK) return fail("mass matrix", st);
  out[0] = F.data();
  if ((st = drm_kernel_eval(model, &wk, kJ2, in, out)) != DRM_OK) return fail("jacobian tip2", st);
  xy_rows(nv, F, J2);
  if ((st = drm_kernel_eval(model, &wk, kJ4, in, out)) != DRM_OK) return fail("jacobian tip4", st);
  xy_rows(nv, F, J4);

  const size_t nwork_drm = drm_drme_work_size(nv, 2, 2), nwork_ell = drm_ellipsoid_work_size(2, nv);
  std::vector<double> work(nwork_drm > nwork_ell ? nwork_drm : nwork_ell);
  const double rtol = 1e-9;
  st = drm_drme_matrix(nv, 2, 2, M.data(), J2.data(), J4.data(), nullptr, nullptr, nullptr, rtol, A.data(), nullptr,
                      nullptr, work.data(), work.size());
  if (st != DRM_OK) return fail("drm_drme_matrix", st);
  drm_ellipsoid e;
  st = drm_ellipsoid_analyze(2, nv, A.data(), rtol, s.data(), nullptr, &e, work.data(), work.size());
  if (st != DRM_OK) return fail("drm_ellipsoid_analyze", st);

  std::printf("M[0][0] = %.9f kg m^2\n", M[0]);
  std::printf("DRMM(tip2 | tip4) = %.9f (rank %d)\n", e.measure, e.rank);
  return 0;
}
