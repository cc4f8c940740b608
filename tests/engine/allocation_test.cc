// The closed-loop right-hand side allocates nothing on the heap. This binary replaces the
// global operator new with a counting one, so it is its own test module.
#include <gtest/gtest.h>

#include <atomic>
#include <cstdlib>
#include <new>

#include "engine/closed_loop.h"
#include "engine/registry.h"
#include "tests/engine/paper_scenario.h"

namespace {
std::atomic<long> g_allocations{0};
}  // namespace

void* operator new(std::size_t size) {
  ++g_allocations;
  if (void* p = std::malloc(size == 0 ? 1 : size)) return p;
  throw std::bad_alloc();
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }

namespace nonholo {
namespace {

TEST(RightHandSide, AllocatesNothing) {
  const Scenario s = PaperScenario();
  const auto plant = MakePlant(s.plant);
  const auto reference = MakeReference(s.reference);
  for (std::size_t i = 0; i < s.controllers.size(); ++i) {
    const auto controller = MakeController(s, i);
    const ClosedLoop loop(*plant, *reference, *controller, s.disturbance);
    std::vector<double> x = loop.InitialState(s.initial), dxdt(x.size());
    const long before = g_allocations.load();
    for (int k = 0; k < 1000; ++k) loop.Derivative(1e-3 * k, x.data(), dxdt.data());
    EXPECT_EQ(g_allocations.load() - before, 0) << controller->type();
  }
}

TEST(RightHandSide, CounterSeesAllocations) {
  const long before = g_allocations.load();
  auto* v = new std::vector<double>(100);
  delete v;
  EXPECT_GE(g_allocations.load() - before, 2);  // the vector and its buffer
}

}  // namespace
}  // namespace nonholo
