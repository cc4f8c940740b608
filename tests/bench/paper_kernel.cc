// The yardstick as a whole process: `build/tests/bench/paper_kernel [DURATION [H]]` integrates
// the hand-fused single-stage paper closed loop (paper_kernel.h) by RK4 over DURATION seconds
// (default 20) at step H (default 1e-4) and prints the Table I norms, so that its whole-process
// time can be set against `nonholo simulate FILE --json` of the same run.
#include "tests/bench/paper_kernel.h"

#include <chrono>
#include <cstdio>
#include <cstdlib>

int main(int argc, char** argv) {
  const double duration = argc > 1 ? std::atof(argv[1]) : 20.0;
  const double h = argc > 2 ? std::atof(argv[2]) : 1e-4;
  const auto start = std::chrono::steady_clock::now();
  const nonholo::bench::KernelResult r = nonholo::bench::RunPaperKernel(duration, h);
  const double wall =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  std::printf(
      "{\"e_q\": %.17g, \"e_u\": %.17g, \"tau\": %.17g, \"rhs_evals\": %ld, \"wall_time\": %.6f}\n",
      r.e_q, r.e_u, r.tau, r.rhs_evals, wall);
  return 0;
}
