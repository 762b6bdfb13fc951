// How many of its threads a World uses in each step.
//
// Every stage of the step gives the same bits for any thread count (the
// work splits are fixed, the colours are swept in order; test
// Pile.FinalStateHashIsReproducibleAndThreadIndependent), so the number of
// threads is free to change from one step to the next without changing the
// run. A step has some 20 parallel regions and 100 PGS sweeps, each ending
// in a wait for the slowest thread. On a busy machine (another process on
// one of the cores, a shared cluster node) a thread that the OS has
// descheduled holds every such wait up for a time slice, and 2 threads ran
// 4-5x slower than 1 (bench/README.md). Spinning less does not help: the
// waiting is for a thread that is not running.
//
// So the governor measures instead of guessing. It runs the steps with its
// current count, and every so often probes a few steps with the neighbouring
// count (half or double, within [1, max]); it keeps whichever costs less
// wall time per unit of work (contact updates). On an idle machine the probes
// cost well under 1 % of the run; on a busy one the run drops to the count that
// the machine can give it, and it rises again when the machine frees up.
#pragma once

namespace berm_sim {

class ThreadGovernor {
 public:
  /// Steps measured with the current count before a probe (doubled after
  /// each probe that loses, up to kMaxMeasureSteps, so that a probe on a
  /// count that is much worse costs little), steps of a probe, and the first
  /// steps of a probe that are not counted (thread start-up).
  static constexpr int kMeasureSteps = 120;
  static constexpr int kMaxMeasureSteps = 1920;
  /// The first window of a run, and the window after a switch (which then
  /// probes the count just left): a bad count costs at most this many steps.
  static constexpr int kShortMeasureSteps = 16;
  static constexpr int kProbeSteps = 8;
  static constexpr int kProbeWarmup = 2;
  /// A probe wins when its cost is below this fraction of the current one.
  static constexpr double kSwitchRatio = 0.92;

  /// max_threads: the most threads a step may use (Settings::threads);
  /// adaptive false: always max_threads. Call before each step; a change of
  /// either restarts the measurement.
  void configure(int max_threads, bool adaptive);

  /// Threads for the next step.
  int threads() const { return probing_ ? probe_ : current_; }

  /// The step just run took wall_s seconds for `work` units (any measure
  /// proportional to the step's cost at a fixed thread count).
  void record(double wall_s, double work);

  /// Counts chosen so far (probes excluded), for statistics.
  int current() const { return current_; }

 private:
  int nextProbe() const;

  int max_ = 1;
  bool adaptive_ = true;
  int current_ = 1;
  int probe_ = 1;
  bool probing_ = false;
  bool probe_down_ = true;  // which neighbour the next probe tries
  int steps_ = 0;           // steps in the current phase
  int measure_steps_ = kMeasureSteps;
  double wall_ = 0.0, work_ = 0.0;            // the current count's sums
  double probe_wall_ = 0.0, probe_work_ = 0.0;  // the probe's sums
};

}  // namespace berm_sim
