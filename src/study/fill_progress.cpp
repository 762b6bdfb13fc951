#include "berm_sim/study/fill_progress.h"

#include <cstdarg>
#include <utility>

namespace berm_sim {

namespace {

std::string format(const char* f, ...) __attribute__((format(printf, 1, 2)));
std::string format(const char* f, ...) {
  char buf[512];
  va_list ap;
  va_start(ap, f);
  std::vsnprintf(buf, sizeof buf, f, ap);
  va_end(ap);
  return buf;
}

std::string phaseName(const FillProgress& p) {
  const std::string phase = p.phase;
  if (phase == "insert" || phase == "settle")
    return format("fill round %d, %s", p.round, phase == "insert" ? "inserting" : "settling");
  if (phase == "relax") return "relaxing without the flanks";
  return phase;
}

}  // namespace

std::string describeFillProgress(const FillProgress& p) {
  const std::string what = phaseName(p);
  if (std::string(p.phase) == "insert")
    return format("%s: %zu particles in the mould, %zu to place", what.c_str(), p.particles, p.pending);
  std::string left_out;
  if (p.exclude_fraction > 0.0) left_out = format(" without the fastest %.2g %%", 100.0 * p.exclude_fraction);
  return format("%s %.2f s (after %.2f s of fill): %zu particles, KE %.2e J per particle%s (settled below %.2e)",
                what.c_str(), p.phase_s, p.fill_s, p.particles, p.ke_per_particle_j, left_out.c_str(),
                p.ke_threshold_j);
}

std::string fillProgressPhase(const FillProgress& p) {
  const std::string phase = p.phase;
  if (phase == "insert") return format("fill round %d, inserting, %zu to place", p.round, p.pending);
  if (phase == "relax") return format("relaxing %.2f s", p.phase_s);
  return format("%s %.2f s", phaseName(p).c_str(), p.phase_s);
}

FillProgressPrinter::FillProgressPrinter(std::string prefix, double interval_s, std::FILE* out)
    : prefix_(std::move(prefix)), interval_s_(interval_s), out_(out) {}

void FillProgressPrinter::operator()(const FillProgress& p) {
  const auto now = std::chrono::steady_clock::now();
  if (!started_) {
    start_ = now;
    started_ = true;
  }
  const double wall = std::chrono::duration<double>(now - start_).count();
  const std::string phase = p.phase;
  const bool starts = phase != phase_ || p.round != round_;
  if (!starts && wall < next_) return;
  phase_ = phase;
  round_ = p.round;
  next_ = wall + interval_s_;
  std::fprintf(out_, "%s: %s, %.0f s wall\n", prefix_.c_str(), describeFillProgress(p).c_str(), wall);
  std::fflush(out_);
}

}  // namespace berm_sim
