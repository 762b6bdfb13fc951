// Stand-ins for sweep tests (test_sweep.cpp, test_sweep_slurm.cpp): a
// backend that writes marker berm files and returns a synthetic stopping
// curve instead of simulating.
#pragma once

#include <dirent.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cstdint>
#include <cstdlib>
#include <fstream>
#include <map>
#include <sstream>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "berm_sim/assets/asset_error.h"
#include "berm_sim/assets/output_files.h"
#include "berm_sim/core/world.h"
#include "berm_sim/study/sweep.h"

namespace berm_sim {
namespace {

std::string tempDir() {
  char tmpl[] = "/tmp/berm_sim_sweep_XXXXXX";
  const char* d = ::mkdtemp(tmpl);
  if (!d) throw std::runtime_error("mkdtemp failed");
  return d;
}

std::size_t countResults(const std::string& runs_dir) {
  std::size_t n = 0;
  DIR* d = ::opendir(runs_dir.c_str());
  if (!d) return 0;
  while (dirent* e = ::readdir(d)) {
    const std::string name = e->d_name;
    if (name != "." && name != ".." && fileExists(runs_dir + "/" + name + "/result.json")) ++n;
  }
  ::closedir(d);
  return n;
}

/// The rows of a CSV table (no quoting) as maps from its header's names.
std::vector<std::map<std::string, std::string>> readCsv(const std::string& file) {
  std::vector<std::map<std::string, std::string>> rows;
  std::ifstream in(file);
  auto split = [](const std::string& line) {
    std::vector<std::string> out;
    std::stringstream ss(line);
    std::string cell;
    while (std::getline(ss, cell, ',')) out.push_back(cell);
    if (!line.empty() && line.back() == ',') out.push_back("");
    return out;
  };
  std::string line;
  if (!std::getline(in, line)) return rows;
  const std::vector<std::string> header = split(line);
  while (std::getline(in, line)) {
    const std::vector<std::string> cells = split(line);
    if (cells.size() != header.size()) throw std::runtime_error(file + ": a row of another width: " + line);
    std::map<std::string, std::string> row;
    for (std::size_t i = 0; i < header.size(); ++i) row[header[i]] = cells[i];
    rows.push_back(row);
  }
  return rows;
}

/// Synthetic stopping curve: the front-most wheel stops at
/// x = -3 + slope * v + seedShift(seed) (berm frame), for every
/// configuration: each berm realisation (seed) a little further or shorter.
constexpr double kX0 = -3.0;
double slope(const std::string& berm) { return berm == "Tri" ? 0.2 : 0.15; }
/// Seed 1 (the default) 0, seed 2 +0.5 m, seed 3 -1 m, others 0.1 m per seed.
double seedShift(std::uint64_t seed) {
  return seed == 1 ? 0.0 : seed == 2 ? 0.5 : seed == 3 ? -1.0 : 0.1 * static_cast<double>(seed);
}
/// The marker a fake berm file holds.
std::string fakeBermMarker(const ScenarioSpec& s) {
  return "fake berm " + s.berm.type + (s.seed == 1 ? std::string() : " seed " + std::to_string(s.seed));
}

ScenarioResult fakeResult(const ScenarioSpec& s) {
  ScenarioResult r;
  r.scenario = s.scenario;
  r.berm = s.berm.type;
  r.height_m = s.berm.height;
  r.top_width_m = s.berm.top_width;
  r.length_m = s.berm.length;
  r.speed_kmh = s.speed_kmh;
  r.angle_deg = s.angle_deg.value_or(scenarioFacts(s.scenario).default_angle_deg);  // as the run reports it
  r.resolution = s.resolution;
  r.particles = 1234;
  r.lines = criteriaLines(s.berm, s.scenario);
  r.criteria.max_wheel_pos_m = kX0 + slope(s.berm.type) * s.speed_kmh + seedShift(s.seed);
  r.criteria.passed_c1 = r.criteria.max_wheel_pos_m >= r.lines.c1_x;
  r.criteria.passed_c2 = r.lines.c2_applies && r.criteria.max_wheel_pos_m >= r.lines.c2_x;
  r.stopped = !r.criteria.passed_c2;
  r.end_reason = r.stopped ? "stopped" : "passed";
  return r;
}

/// A backend that never simulates: the berm "file" is a marker, the run the
/// synthetic curve. Counts its calls.
struct FakeBackend {
  std::atomic<int> berms{0}, runs{0};
  int delay_ms = 0;
  double fail_speed = -1.0;  // a run at this speed throws NumericalBlowUp
  /// A berm reports a relaxation at 0.5 s (berm_progress) and then takes
  /// this long, for the sweep's status line.
  int berm_delay_ms = 0;
  SweepBackend backend() {
    SweepBackend b;
    b.make_berm = [this](const ScenarioSpec& s, const std::string& file) {
      ++berms;
      // The spec it gets is the berm's, without a file to load.
      if (!s.berm_file.empty()) throw std::logic_error("berm spec has a berm file");
      if (berm_delay_ms) {
        if (!s.berm_progress) throw std::logic_error("berm spec without a progress callback");
        FillProgress p;
        p.phase = "relax";
        p.phase_s = 0.5;
        s.berm_progress(p);
        std::this_thread::sleep_for(std::chrono::milliseconds(berm_delay_ms));
      }
      writeFileAtomically(file, fakeBermMarker(s) + "\n");
      return std::size_t(1234);
    };
    // A marker of another geometry (or seed) stands for a berm made another way.
    b.check_berm = [](const ScenarioSpec& s, const std::string& file) {
      if (readTextFile(file) != fakeBermMarker(s))
        throw AssetError(file, "header", "was generated with other parameters (fake)");
    };
    b.run = [this](const ScenarioSpec& s) {
      if (!fileExists(s.berm_file)) throw std::logic_error("run started before its berm existed: " + s.berm_file);
      if (readTextFile(s.berm_file) != fakeBermMarker(s))
        throw std::logic_error("run on the berm of another seed or geometry: " + s.berm_file);
      ++runs;
      if (delay_ms) std::this_thread::sleep_for(std::chrono::milliseconds(delay_ms));
      if (s.speed_kmh == fail_speed) throw NumericalBlowUp(123, "fake blow-up at " + std::to_string(s.speed_kmh));
      return fakeResult(s);
    };
    return b;
  }
};

}  // namespace
}  // namespace berm_sim
