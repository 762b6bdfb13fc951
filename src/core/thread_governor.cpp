// The per-step thread count (thread_governor.h).
#include "berm_sim/core/thread_governor.h"

#include <algorithm>

namespace berm_sim {

void ThreadGovernor::configure(int max_threads, bool adaptive) {
  max_threads = std::max(1, max_threads);
  if (max_threads == max_ && adaptive == adaptive_) return;
  max_ = max_threads;
  adaptive_ = adaptive;
  current_ = max_;
  probing_ = false;
  probe_down_ = true;
  steps_ = 0;
  measure_steps_ = kShortMeasureSteps;
  wall_ = work_ = probe_wall_ = probe_work_ = 0.0;
}

int ThreadGovernor::nextProbe() const {
  const int down = std::max(1, current_ / 2);
  const int up = std::min(max_, current_ * 2);
  if (current_ >= max_) return down;
  if (current_ <= 1) return up;
  return probe_down_ ? down : up;
}

void ThreadGovernor::record(double wall_s, double work) {
  if (!adaptive_ || max_ <= 1 || !(work > 0.0) || !(wall_s >= 0.0)) return;
  ++steps_;
  if (!probing_) {
    wall_ += wall_s;
    work_ += work;
    if (steps_ < measure_steps_) return;
    probe_ = nextProbe();
    probing_ = probe_ != current_;
    steps_ = 0;
    probe_wall_ = probe_work_ = 0.0;
    if (!probing_) wall_ = work_ = 0.0;
    return;
  }
  if (steps_ > kProbeWarmup) {
    probe_wall_ += wall_s;
    probe_work_ += work;
  }
  if (steps_ < kProbeWarmup + kProbeSteps) return;
  const double cost = wall_ / work_, probe_cost = probe_wall_ / probe_work_;
  if (probe_cost < kSwitchRatio * cost) {
    // Switched: soon probe the count just left, so that a switch on a
    // lucky probe (a machine whose load comes and goes) is undone quickly.
    probe_down_ = probe_ > current_;
    current_ = probe_;
    measure_steps_ = kShortMeasureSteps;
  } else {
    measure_steps_ = measure_steps_ < kMeasureSteps ? kMeasureSteps : std::min(2 * measure_steps_, kMaxMeasureSteps);
    probe_down_ = !probe_down_;
  }
  probing_ = false;
  steps_ = 0;
  wall_ = work_ = 0.0;
}

}  // namespace berm_sim
