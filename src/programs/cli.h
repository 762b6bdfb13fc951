// Helpers shared by the berm_sim commands (argument parsing, usage errors).
#pragma once

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <functional>
#include <initializer_list>
#include <string>
#include <utility>

#include "berm_sim/assets/yaml_util.h"
#include "berm_sim/study/mould_fill.h"

namespace berm_sim::cli {

/// Prints "berm_sim: <msg>", a blank line and the command's usage text to
/// stderr and exits with status 2.
[[noreturn]] inline void usageError(const std::string& msg, const char* usage) {
  std::fprintf(stderr, "berm_sim: %s\n\n%s", msg.c_str(), usage);
  std::exit(2);
}

/// A finite number, or a usage error naming the option.
inline double parseNumber(const std::string& opt, const std::string& text, const char* usage) {
  char* end = nullptr;
  const double v = std::strtod(text.c_str(), &end);
  if (end == text.c_str() || *end != '\0' || !std::isfinite(v)) usageError(opt + ": not a number: '" + text + "'", usage);
  return v;
}

/// Parses `berm_sim <command> [--file F] [--name value | --flag]...`: first
/// the YAML map of --file (a list value joined with commas), then the
/// command line, which overrides it. `set(name, value)` takes each option
/// (a flag named in `flags` gets "true"). Returns false when -h/--help
/// printed the usage (the caller returns 0).
template <class Set>
bool parseOptions(int argc, char** argv, const char* usage, std::initializer_list<const char*> flags, Set set) {
  auto isFlag = [&](const std::string& n) {
    for (const char* f : flags)
      if (n == f) return true;
    return false;
  };
  for (int i = 2; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "-h" || a == "--help") {
      std::fputs(usage, stdout);
      return false;
    }
    if (a != "--file") continue;
    if (i + 1 >= argc) usageError("--file needs a value", usage);
    const YamlNode y = YamlNode::loadFile(argv[i + 1]);
    for (const std::string& k : y.keys()) {
      const YamlNode v = y.child(k);
      std::string text;
      if (v.isSequence()) {
        for (const YamlNode& item : v.items()) text += (text.empty() ? "" : ",") + item.asString();
      } else {
        text = v.asString();
      }
      set(k, text);
    }
  }
  for (int i = 2; i < argc; ++i) {
    const std::string a = argv[i];
    if (a.rfind("--", 0) != 0) usageError("unexpected argument '" + a + "'", usage);
    const std::string name = a.substr(2);
    if (isFlag(name)) {
      set(name, "true");
      continue;
    }
    if (i + 1 >= argc) usageError(a + " needs a value", usage);
    const std::string v = argv[++i];
    if (name != "file") set(name, v);
  }
  return true;
}

/// Prints the progress of a berm generation (BermSpec::progress) to stderr:
/// a line when a phase or fill round starts and one every `interval_s` of
/// wall time in between, each with the wall time since the first. Pass it by
/// std::ref: generateBerm copies the callback into the fill.
class FillProgressPrinter {
 public:
  explicit FillProgressPrinter(std::string prefix, double interval_s = 30.0)
      : prefix_(std::move(prefix)), interval_s_(interval_s) {}

  void operator()(const FillProgress& p) {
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
    char what[96];
    if (phase == "insert" || phase == "settle")
      std::snprintf(what, sizeof what, "fill round %d, %s", p.round, phase == "insert" ? "inserting" : "settling");
    else
      std::snprintf(what, sizeof what, "%s", phase == "relax" ? "relaxing without the flanks" : p.phase);
    if (phase == "insert") {
      std::fprintf(stderr, "%s: %s: %zu particles in the mould, %zu to place, %.0f s wall\n", prefix_.c_str(), what,
                   p.particles, p.pending, wall);
    } else {
      std::fprintf(stderr,
                   "%s: %s %.2f s (after %.2f s of fill): %zu particles, KE %.2e J per particle (settled below "
                   "%.2e), %.0f s wall\n",
                   prefix_.c_str(), what, p.phase_s, p.fill_s, p.particles, p.ke_per_particle_j, p.ke_threshold_j,
                   wall);
    }
  }

 private:
  std::string prefix_;
  double interval_s_;
  bool started_ = false;
  std::chrono::steady_clock::time_point start_;
  std::string phase_;
  int round_ = -1;
  double next_ = 0.0;
};

}  // namespace berm_sim::cli
