// The closed-loop right-hand side and the per-sample observer (observation and metric
// accumulators) allocate nothing on the heap, for the compiled loops and for the general one.
// This binary replaces the global operator new with a counting one, so it is its own test module.
#include <gtest/gtest.h>

#include <atomic>
#include <cstdlib>
#include <new>

#include "engine/simulation/closed_loop.h"
#include "engine/simulation/metrics.h"
#include "engine/simulation/registry.h"
#include "tests/engine/paper_scenario.h"

namespace {
std::atomic<long> g_allocations{0};
}  // namespace

// The replacements are not inlined, so that the compiler does not pair malloc or free with the
// operator new or delete it sees at a call site.
[[gnu::noinline]] void* operator new(std::size_t size) {
  ++g_allocations;
  if (void* p = std::malloc(size == 0 ? 1 : size)) return p;
  throw std::bad_alloc();
}
[[gnu::noinline]] void operator delete(void* p) noexcept { std::free(p); }
[[gnu::noinline]] void operator delete(void* p, std::size_t) noexcept { std::free(p); }

namespace nonholo {
namespace {

/// Runs check(loop, label) on the closed loop of every controller of the paper scenario, compiled
/// and through the general interfaces.
template <class Check>
void ForEveryLoop(Check&& check) {
  const Scenario s = PaperScenario();
  for (std::size_t i = 0; i < s.controllers.size(); ++i) {
    for (bool compiled : {true, false}) {
      VisitClosedLoop(s, i, compiled, [&](const auto& loop) {
        check(loop, s, ControllerType(s.controllers[i]) + (compiled ? " compiled" : " general"));
        return 0;
      });
    }
  }
}

TEST(RightHandSide, AllocatesNothing) {
  ForEveryLoop([](const auto& loop, const Scenario& s, const std::string& label) {
    auto x = loop.InitialState(s.initial), dxdt = x;
    const long before = g_allocations.load();
    for (int k = 0; k < 1000; ++k) loop.Derivative(1e-3 * k, x.data(), dxdt.data());
    EXPECT_EQ(g_allocations.load() - before, 0) << label;
  });
}

TEST(Observer, AllocatesNothing) {
  ForEveryLoop([](const auto& loop, const Scenario& s, const std::string& label) {
    const auto x = loop.InitialState(s.initial);
    typename std::decay_t<decltype(loop)>::Sample sample;
    SignalRecorder e_q(3, 1e-4, 0.05, 0), e_u(2, 1e-4, 0.05, 0), tau(2, 1e-4, 0.05, 0);
    LoopGridReference grid(loop, 1e-4);
    // Sizes the general loop's vectors.
    loop.template Observe<true>(0.0, x.data(), grid.At(0, x.data()), &sample);
    const long before = g_allocations.load();
    for (std::size_t k = 0; k < 1000; ++k) {
      const auto ref = grid.At(k, x.data());
      if (k % 10 == 0) {
        loop.template Observe<true>(1e-4 * k, x.data(), ref, &sample);
      } else {
        loop.template Observe<false>(1e-4 * k, x.data(), ref, &sample);
      }
      e_q.Add(sample.e_q);
      e_u.Add(sample.e_u);
      tau.Add(sample.control.tau);
    }
    EXPECT_EQ(g_allocations.load() - before, 0) << label;
    EXPECT_EQ(tau.size(), 1000u);
  });
}

TEST(RightHandSide, CounterSeesAllocations) {
  const long before = g_allocations.load();
  std::vector<double> v(100);
  EXPECT_EQ(g_allocations.load() - before, 1) << v.size();  // the vector's buffer
}

}  // namespace
}  // namespace nonholo
