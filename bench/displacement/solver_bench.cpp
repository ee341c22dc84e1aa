// One displacement solve on the paper's geometry: start (0, 0, 100, 0, 0, 0), noise-free spots of
// the truth (0.1, 1.02, 100, 0.001, 0.002, 0.003), all iterations plus singular values and
// covariance. BM_CeresSolve solves the same 8 whitened spot residuals + z prior with Ceres
// (AutoDiffCostFunction, DENSE_QR), including problem construction and ceres::Covariance.
#include <benchmark/benchmark.h>

#include "civnav/displacement/solver.h"

#ifdef CIVNAV_HAVE_CERES
#include <ceres/ceres.h>
#endif

namespace civnav::displacement {
namespace {

Vector6 Truth() { return (Vector6() << 0.1, 1.02, 100, 0.001, 0.002, 0.003).finished(); }
Vector6 Start() { return (Vector6() << 0, 0, 100, 0, 0, 0).finished(); }
constexpr double kSigma = 0.001;

void BM_CivnavSolve(benchmark::State& state, SolverOptions::Method method) {
  const ModuleGeometry g = ModuleGeometry::Paper();
  SolverOptions o;
  o.method = method;
  const Solver solver(g, o);
  const Observation obs = PredictAll(g, Truth(), kSigma);
  const Vector6 start = Start();
  Vector6 est;
  for (auto _ : state) {
    SolveSummary s = solver.Solve(obs, start, &est);
    benchmark::DoNotOptimize(s);
    benchmark::DoNotOptimize(est);
  }
  const SolveSummary s = solver.Solve(obs, start, &est);
  if (s.status != SolveStatus::kConverged || (est - Truth()).cwiseAbs().maxCoeff() > 1e-9)
    state.SkipWithError("civnav solve did not reach the truth");
  state.counters["iterations"] = s.iterations;
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK_CAPTURE(BM_CivnavSolve, GaussNewton, SolverOptions::Method::kGaussNewton)
    ->Name("BM_CivnavSolve");
BENCHMARK_CAPTURE(BM_CivnavSolve, LevenbergMarquardt, SolverOptions::Method::kLevenbergMarquardt)
    ->Name("BM_CivnavSolveLM");

#ifdef CIVNAV_HAVE_CERES

template <typename T>
Eigen::Matrix<T, 3, 3> Rotation(const T* p) {
  using std::cos;
  using std::sin;
  Eigen::Matrix<T, 3, 3> Rx, Ry, Rz;
  const T z(0), o(1);
  Rx << o, z, z, z, cos(p[3]), -sin(p[3]), z, sin(p[3]), cos(p[3]);
  Ry << cos(p[4]), z, sin(p[4]), z, o, z, -sin(p[4]), z, cos(p[4]);
  Rz << cos(p[5]), -sin(p[5]), z, sin(p[5]), cos(p[5]), z, z, z, o;
  return Rx * Ry * Rz;
}

// The same rows as civnav's solver: screen A spots, screen B spots, z prior; whitened.
struct SpotResiduals {
  const ModuleGeometry* g;
  const Observation* obs;
  double prior_sigma;
  template <typename T>
  bool operator()(const T* p, T* r) const {
    const Eigen::Matrix<T, 3, 3> R = Rotation(p);
    const Eigen::Matrix<T, 3, 1> t(p[0], p[1], p[2]);
    int row = 0;
    for (const Spot& s : obs->spots) {
      Eigen::Matrix<T, 3, 1> o, d;
      if (s.screen == Screen::kA) {
        const Laser& l = g->lasers_b[s.laser];
        o = R * l.origin_m.cast<T>() + t;
        d = R * l.direction.cast<T>();
      } else {
        const Laser& l = g->lasers_a[s.laser];
        o = R.transpose() * (l.origin_m.cast<T>() - t);
        d = R.transpose() * l.direction.cast<T>();
      }
      const T sb = -o.z() / d.z();
      r[row++] = (T(s.uv_m.x()) - (o.x() + sb * d.x())) / T(s.sigma_m);
      r[row++] = (T(s.uv_m.y()) - (o.y() + sb * d.y())) / T(s.sigma_m);
    }
    r[row] = (T(g->nominal_distance_m) - p[2]) / T(prior_sigma);
    return true;
  }
};

void BM_CeresSolve(benchmark::State& state) {
  const ModuleGeometry g = ModuleGeometry::Paper();
  const Observation obs = PredictAll(g, Truth(), kSigma);
  const double prior_sigma = SolverOptions{}.z_prior_sigma_m;
  ceres::Solver::Options options;
  options.linear_solver_type = ceres::DENSE_QR;
  options.max_num_iterations = 20;
  options.logging_type = ceres::SILENT;
  options.minimizer_progress_to_stdout = false;
  options.function_tolerance = 1e-16;
  options.gradient_tolerance = 1e-16;
  options.parameter_tolerance = 1e-12;
  options.num_threads = 1;
  ceres::Covariance::Options cov_options;
  cov_options.algorithm_type = ceres::DENSE_SVD;
  cov_options.num_threads = 1;
  double p[6];
  double cov[36];
  int iterations = 0;
  for (auto _ : state) {
    Eigen::Map<Vector6> pm(p);
    pm = Start();
    ceres::Problem problem;
    problem.AddResidualBlock(new ceres::AutoDiffCostFunction<SpotResiduals, 9, 6>(
                                 new SpotResiduals{&g, &obs, prior_sigma}),
                             nullptr, p);
    ceres::Solver::Summary summary;
    ceres::Solve(options, &problem, &summary);
    ceres::Covariance covariance(cov_options);
    std::vector<std::pair<const double*, const double*>> blocks = {{p, p}};
    if (!covariance.Compute(blocks, &problem)) state.SkipWithError("ceres covariance failed");
    covariance.GetCovarianceBlock(p, p, cov);
    iterations = static_cast<int>(summary.iterations.size());
    benchmark::DoNotOptimize(cov);
  }
  if ((Eigen::Map<const Vector6>(p) - Truth()).cwiseAbs().maxCoeff() > 1e-8)
    state.SkipWithError("ceres did not reach the truth");
  state.counters["iterations"] = iterations;
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_CeresSolve);

#endif  // CIVNAV_HAVE_CERES

}  // namespace
}  // namespace civnav::displacement

BENCHMARK_MAIN();
