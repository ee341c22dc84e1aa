// Solves the paper's problem with an installed civnav and encodes the result as a message.
#include <cmath>
#include <cstdio>

#include <civnav/displacement/solver.h>
#include <civnav/displacement_t.hpp>

int main() {
  using namespace civnav::displacement;
  const ModuleGeometry geometry = ModuleGeometry::Paper();
  Vector6 truth;
  truth << 0.1, 1.02, 100, 0.001, 0.002, 0.003;
  const Observation obs = PredictAll(geometry, truth, 0.001);
  Solver solver(geometry, SolverOptions{});
  Vector6 start;
  start << 0, 0, 100, 0, 0, 0;
  Vector6 estimate;
  const SolveSummary summary = solver.Solve(obs, start, &estimate);
  civnav::displacement_t msg{};
  for (int i = 0; i < 6; ++i) msg.pose[i] = estimate[i];
  msg.iterations = static_cast<int16_t>(summary.iterations);
  const int size = msg.getEncodedSize();
  std::printf("consumer: %s, x = %.6f m, encoded %d bytes\n", summary.BriefReport().c_str(),
              estimate[0], size);
  return std::fabs(estimate[0] - 0.1) < 1e-6 ? 0 : 1;
}
