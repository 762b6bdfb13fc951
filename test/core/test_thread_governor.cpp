// ThreadGovernor (thread_governor.h): the per-step thread count follows the
// measured cost, on a synthetic machine whose cost per unit of work for each
// thread count is given.
#include <array>
#include <functional>

#include <gtest/gtest.h>

#include "berm_sim/core/thread_governor.h"

using berm_sim::ThreadGovernor;

namespace {

/// Runs `steps` steps of 1000 work units each on a machine where a step on t
/// threads costs cost(t) per unit; returns the number of steps run on each
/// count in [1, 8] (index t).
std::array<int, 9> run(ThreadGovernor& g, int steps, const std::function<double(int)>& cost) {
  std::array<int, 9> share{};
  for (int i = 0; i < steps; ++i) {
    const int t = g.threads();
    ++share[t];
    g.record(1000.0 * cost(t), 1000.0);
  }
  return share;
}

}  // namespace

TEST(ThreadGovernor, AnIdleMachineKeepsEveryThreadAndProbesRarely) {
  ThreadGovernor g;
  g.configure(2, true);
  const auto share = run(g, 20000, [](int t) { return t == 2 ? 0.6 : 1.0; });
  EXPECT_EQ(g.current(), 2);
  // Probes on one thread: 10 steps after 16, 120, 240, ..., then every 1920.
  const int probe = ThreadGovernor::kProbeSteps + ThreadGovernor::kProbeWarmup;
  EXPECT_GE(share[1], 10 * probe);
  EXPECT_LT(share[1], 0.01 * 20000) << "probing costs under 1 % of the steps";
}

TEST(ThreadGovernor, ABusyMachineDropsToOneThreadAndComesBackWhenItFreesUp) {
  ThreadGovernor g;
  g.configure(2, true);
  // Another process on a core: the second thread is descheduled at every
  // wait, and 2 threads cost 4x what 1 does (as measured, bench/README.md).
  const auto busy = run(g, 10000, [](int t) { return t == 2 ? 4.0 : 1.0; });
  EXPECT_EQ(g.current(), 1);
  EXPECT_GT(busy[1], 0.97 * 10000);
  // Within one backed-off measuring window (1920 steps) after the machine frees up.
  const auto idle = run(g, 4000, [](int t) { return t == 2 ? 0.6 : 1.0; });
  EXPECT_EQ(g.current(), 2);
  EXPECT_GT(idle[2], 0.5 * 4000);
}

TEST(ThreadGovernor, ClimbsToTheCheapestCountOfAWideNode) {
  ThreadGovernor g;
  g.configure(8, true);
  // Four cores free: beyond 4 threads every wait meets a descheduled thread.
  const auto cost = [](int t) { return t <= 4 ? 1.0 / t : 2.0; };
  run(g, 20000, cost);
  EXPECT_EQ(g.current(), 4);
}

TEST(ThreadGovernor, OffOrOneThreadMeansExactlyMax) {
  ThreadGovernor off;
  off.configure(2, false);
  EXPECT_EQ(run(off, 2000, [](int t) { return t == 2 ? 4.0 : 1.0; })[2], 2000);
  ThreadGovernor one;
  one.configure(1, true);
  EXPECT_EQ(run(one, 2000, [](int) { return 1.0; })[1], 2000);
  // Reconfiguring restarts at the new maximum.
  off.configure(4, false);
  EXPECT_EQ(off.threads(), 4);
}
