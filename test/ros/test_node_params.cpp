// The node's parameters (node_params.h) against the run parameters' table
// (run_parameters.h), without a roscore: NodeParams' defaults are the
// table's (the command line's but for the speed, stated in the table),
// validateNodeParams checks every run parameter by its row (ends accepted,
// beyond refused, "~name must be in ..."), and a goal's and the legacy
// service's "unset" spellings (-1, 0) become std::nullopt.
#include <gtest/gtest.h>

#include <algorithm>
#include <stdexcept>
#include <string>

#include "berm_sim/ros/node_params.h"
#include "berm_sim/study/run_parameters.h"

using namespace berm_sim;

namespace {

/// The message validateNodeParams refuses `p` with, or "".
std::string refusal(const NodeParams& p) {
  try {
    validateNodeParams(p);
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "";
}

/// The node's number field of a run parameter (nullptr: not a plain number).
double* numberField(NodeParams& p, RunParam id) {
  switch (id) {
    case RunParam::height: return &p.height;
    case RunParam::speed_kmh: return &p.speed_kmh;
    case RunParam::max_time: return &p.max_time;
    case RunParam::h: return &p.h;
    default: return nullptr;
  }
}

int* intField(NodeParams& p, RunParam id) {
  switch (id) {
    case RunParam::iterations: return &p.iterations;
    case RunParam::threads: return &p.threads;
    default: return nullptr;
  }
}

std::optional<double>* unsetField(NodeParams& p, RunParam id) {
  switch (id) {
    case RunParam::top_width: return &p.top_width;
    case RunParam::angle_deg: return &p.angle_deg;
    case RunParam::length: return &p.length;
    default: return nullptr;
  }
}

}  // namespace

TEST(NodeParams, DefaultsAreTheTables) {
  NodeParams p;
  EXPECT_EQ(p.scenario, runDefaultText(RunParam::scenario));
  EXPECT_EQ(p.berm, runDefaultText(RunParam::berm));
  EXPECT_EQ(p.resolution, runDefaultText(RunParam::resolution));
  EXPECT_EQ(p.load, runDefaultText(RunParam::load));
  EXPECT_EQ(p.berm_file, "");
  EXPECT_EQ(static_cast<double>(p.seed), nodeDefault(RunParam::seed));
  for (const RunParameter& r : kRunParameters) {
    if (!(r.uses & kUseNode)) continue;
    if (double* f = numberField(p, r.id)) EXPECT_EQ(*f, nodeDefault(r.id)) << r.name;
    if (int* f = intField(p, r.id)) EXPECT_EQ(*f, nodeDefault(r.id)) << r.name;
    if (std::optional<double>* f = unsetField(p, r.id)) EXPECT_FALSE(f->has_value()) << r.name;
    // The command line's default, but for the stated exception.
    if (r.id != RunParam::speed_kmh && !r.unset_doc && r.kind != ParamKind::Choice && r.kind != ParamKind::Path)
      EXPECT_EQ(nodeDefault(r.id), runDefault(r.id)) << r.name;
  }
  EXPECT_EQ(p.speed_kmh, 30.0);  // the launch's and make demo's run
  EXPECT_EQ(refusal(p), "");
}

TEST(NodeParams, EveryRunParameterCheckedByItsRow) {
  int checked = 0;
  for (const RunParameter& r : kRunParameters) {
    if (!(r.uses & kUseNode)) continue;
    const double lo = r.range.lo, hi = r.range.hi;
    const double beyond = r.kind == ParamKind::Number ? 1e-6 * std::max(1.0, hi) : 1.0;
    auto at = [&](double v) {
      NodeParams p;
      if (double* f = numberField(p, r.id)) *f = v;
      else if (int* i = intField(p, r.id)) *i = static_cast<int>(v);
      else if (std::optional<double>* u = unsetField(p, r.id)) *u = v;
      return refusal(p);
    };
    NodeParams probe;
    if (!numberField(probe, r.id) && !intField(probe, r.id) && !unsetField(probe, r.id)) continue;
    ++checked;
    EXPECT_EQ(at(lo).empty(), !r.range.lo_open) << r.name;
    EXPECT_EQ(at(hi).empty(), !r.range.hi_open) << r.name;
    const std::string want = "~" + std::string(r.name) + " must be";
    EXPECT_EQ(at(lo - beyond).rfind(want, 0), 0u) << r.name << ": " << at(lo - beyond);
    EXPECT_EQ(at(hi + beyond).rfind(want, 0), 0u) << r.name << ": " << at(hi + beyond);
  }
  EXPECT_EQ(checked, 9);  // height, top_width, length, speed_kmh, angle_deg, max_time, h, iterations, threads
  NodeParams p;
  p.scenario = "back-analysis";
  EXPECT_EQ(refusal(p), "~scenario must be S1, S2, S3 or S4, got 'back-analysis'");
  p = NodeParams();
  p.berm = "tra3";
  EXPECT_EQ(refusal(p), "~berm must be tri, tra1 or tra2, got 'tra3'");
  p = NodeParams();
  p.berm_file = "/nonexistent.berm";
  EXPECT_EQ(refusal(p).rfind("~berm_file: cannot open '/nonexistent.berm'", 0), 0u) << refusal(p);
  // max_time is also bounded by ~max_sim_time_s.
  p = NodeParams();
  p.max_sim_time_s = 10.0;
  EXPECT_EQ(refusal(p), "~max_time must be in (0, 10] s (~max_sim_time_s)");
  p.max_sim_time_s = 601.0;
  EXPECT_EQ(refusal(p), "~max_sim_time_s must be in (0, 600] s");
}

TEST(NodeParams, GoalUnsetSpellings) {
  NodeParams base;
  base.length = 10.0;  // a small berm: mergeGoal estimates its particles
  base.top_width = 1.0;
  berm_sim::RunScenarioGoal g;
  NodeParams p = mergeGoal(base, g);  // nothing asked: the node's
  EXPECT_EQ(p.top_width, 1.0);
  g.has_top_width = true;
  g.top_width = -1.0;
  p = mergeGoal(base, g);
  EXPECT_FALSE(p.top_width.has_value());  // -1: the geometry's
  g.top_width = 0.0;
  EXPECT_EQ(mergeGoal(base, g).top_width, 0.0);  // 0 can be asked
  g.has_angle_deg = true;
  g.angle_deg = -1.0;
  EXPECT_FALSE(mergeGoal(base, g).angle_deg.has_value());
  g.angle_deg = 45.0;
  EXPECT_EQ(mergeGoal(base, g).angle_deg, 45.0);
  g.has_length = true;
  g.length = 0.0;
  p = mergeGoal(base, g);
  EXPECT_FALSE(p.length.has_value());  // 0: the scenario's (30 m)
  EXPECT_EQ(specFromParams(p).berm.length, 30.0);
  g.length = 3.0;
  try {
    mergeGoal(base, g);
    ADD_FAILURE() << "a 3 m berm was taken";
  } catch (const std::invalid_argument& e) {
    EXPECT_EQ(std::string(e.what()), "goal: ~length must be in [5, 200] m");
  }
  g.length = 12.0;
  g.has_height = true;
  g.height = 0.0;  // unlike the service, the action can ask 0 (and is refused for it)
  EXPECT_THROW(mergeGoal(base, g), std::invalid_argument);
}

TEST(NodeParams, ServiceZerosKeepTheNodes) {
  NodeParams base;
  base.length = 10.0;
  base.top_width = 1.0;
  base.angle_deg = 60.0;
  berm_sim::RunScenario::Request r;  // all zero, empty
  NodeParams p = mergeServiceRequest(base, r);
  EXPECT_EQ(p.top_width, 1.0);
  EXPECT_EQ(p.angle_deg, 60.0);
  EXPECT_EQ(p.length, 10.0);
  r.top_width = -1.0;  // negative: the geometry's
  r.angle_deg = -1.0;  // the scenario's
  p = mergeServiceRequest(base, r);
  EXPECT_FALSE(p.top_width.has_value());
  EXPECT_FALSE(p.angle_deg.has_value());
  const ScenarioSpec s = specFromParams(p);
  EXPECT_EQ(s.berm.top_width, 0.0);  // tri's
  EXPECT_FALSE(s.angle_deg.has_value());
}
