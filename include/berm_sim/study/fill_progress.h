// Progress of a berm generation as text: the command line's stderr lines, a
// Slurm task's log and the sweep's status line show where a fill or
// relaxation is (mould_fill.h FillProgress). Large berms take hours.
#pragma once

#include <chrono>
#include <cstdio>
#include <string>

#include "berm_sim/study/mould_fill.h"

namespace berm_sim {

/// What a report says, without a prefix or wall time, e.g.
///   "fill round 2, inserting: 12000 particles in the mould, 5000 to place"
///   "relaxing without the flanks 1.20 s (after 5.00 s of fill): 61031
///    particles, KE 2.30e-05 J per particle without the fastest 0.5 %
///    (settled below 3.52e-05)"
std::string describeFillProgress(const FillProgress& p);

/// The short form for a status line: "fill round 2, settling 0.35 s",
/// "final settle 0.05 s", "relaxing 1.20 s".
std::string fillProgressPhase(const FillProgress& p);

/// Prints reports to `out` as "<prefix>: <describeFillProgress>, <wall> s
/// wall": when a phase or fill round starts and at most once per
/// `interval_s` of wall time in between, the wall time counted from the
/// first report. Pass it by std::ref: generateBerm copies the callback into
/// the fill.
class FillProgressPrinter {
 public:
  explicit FillProgressPrinter(std::string prefix, double interval_s = 30.0, std::FILE* out = stderr);
  void operator()(const FillProgress& p);

 private:
  std::string prefix_;
  double interval_s_;
  std::FILE* out_;
  bool started_ = false;
  std::chrono::steady_clock::time_point start_;
  std::string phase_;
  int round_ = -1;
  double next_ = 0.0;
};

}  // namespace berm_sim
