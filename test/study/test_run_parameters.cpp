// The run parameters' table (run_parameters.h): every row's check accepts
// its range's ends (closed ones) and refuses beyond them, with the message
// naming the parameter as the caller spells it; choices; the defaults that
// ScenarioSpec, SweepSpec and the berm take from the table; the node's "unset"
// spellings; the --help lines, the launch's arg docs and the Markdown
// tables made from it.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <limits>
#include <set>
#include <stdexcept>
#include <string>

#include "berm_sim/study/berm.h"
#include "berm_sim/study/run_parameters.h"
#include "berm_sim/study/scenario.h"
#include "berm_sim/study/sweep.h"

using namespace berm_sim;

namespace {

/// The check's message, or "" when it passes.
std::string refusal(RunParam p, double v, Spelling s = Spelling::Cli) {
  try {
    checkRunParam(p, v, s);
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "";
}

std::string choiceRefusal(RunParam p, const std::string& v, Spelling s = Spelling::Cli) {
  try {
    checkRunChoice(p, v, s);
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "";
}

bool numeric(const RunParameter& r) {
  return r.kind == ParamKind::Number || r.kind == ParamKind::Integer || r.kind == ParamKind::Seed;
}

/// A step beyond an end that is still "just" outside (or inside) it.
double step(double v) { return std::max(1e-9, std::abs(v) * 1e-9); }

}  // namespace

TEST(RunParameters, EveryNumberAcceptsItsRangeAndRefusesBeyond) {
  int rows = 0;
  for (const RunParameter& r : kRunParameters) {
    if (!numeric(r)) continue;
    ++rows;
    const double lo = r.range.lo, hi = r.range.hi;
    const bool whole = r.kind != ParamKind::Number;
    const double in_step = whole ? 1.0 : step(lo);
    // The ends: accepted when closed, refused when open; just inside: accepted.
    EXPECT_EQ(refusal(r.id, lo).empty(), !r.range.lo_open) << r.name << " at " << lo;
    EXPECT_EQ(refusal(r.id, hi).empty(), !r.range.hi_open) << r.name << " at " << hi;
    EXPECT_EQ(refusal(r.id, lo + in_step), "") << r.name;
    EXPECT_EQ(refusal(r.id, hi - (whole ? 1.0 : step(hi))), "") << r.name;
    // Beyond them, and not a number at all: refused.
    EXPECT_NE(refusal(r.id, lo - (whole ? 1.0 : step(lo))), "") << r.name;
    EXPECT_NE(refusal(r.id, hi + (whole ? 1.0 : step(hi))), "") << r.name;
    EXPECT_NE(refusal(r.id, std::numeric_limits<double>::quiet_NaN()), "") << r.name;
    EXPECT_NE(refusal(r.id, std::numeric_limits<double>::infinity()), "") << r.name;
    if (whole) EXPECT_NE(refusal(r.id, lo + 0.5), "") << r.name << ": a fraction";
    // The default (the command line's and the node's) is in the range.
    if (!r.unset_doc) {
      EXPECT_EQ(refusal(r.id, runDefault(r.id)), "") << r.name;
      EXPECT_EQ(refusal(r.id, nodeDefault(r.id)), "") << r.name;
    }
  }
  EXPECT_EQ(rows, 16);
}

TEST(RunParameters, MessagesNameTheParameterAsTheCallerSpellsIt) {
  EXPECT_EQ(refusal(RunParam::height, 0.0), "--height must be in (0, 10] m");
  EXPECT_EQ(refusal(RunParam::height, 11.0, Spelling::Node), "~height must be in (0, 10] m");
  EXPECT_EQ(refusal(RunParam::speed_kmh, 250.0), "--speed-kmh must be in (0, 200] km/h");
  EXPECT_EQ(refusal(RunParam::skid_ratio, 1.0), "--skid-ratio must be in (0, 1)");
  EXPECT_EQ(refusal(RunParam::h, 0.05), "--h must be in [1e-5, 0.01] s");
  EXPECT_EQ(refusal(RunParam::h, 0.0, Spelling::Node), "~h must be in [1e-5, 0.01] s");
  EXPECT_EQ(refusal(RunParam::iterations, 2.5), "--iterations must be an integer in [1, 10000]");
  EXPECT_EQ(refusal(RunParam::threads, 0.0, Spelling::Node), "~threads must be an integer in [1, 256]");
  EXPECT_EQ(refusal(RunParam::seed, -1.0, Spelling::Node), "~seed must be an integer in [0, 9e15]");
  EXPECT_EQ(refusal(RunParam::top_width, 21.0), "--top-width must be in [0, 20] m");
  EXPECT_EQ(refusal(RunParam::batter_deg, 85.0), "--batter-deg must be in (5, 85) deg");
  // Unset passes every check.
  EXPECT_NO_THROW(checkRunParam(RunParam::length, std::optional<double>(), Spelling::Cli));
  EXPECT_THROW(checkRunParam(RunParam::length, std::optional<double>(0.0), Spelling::Cli), std::invalid_argument);
}

TEST(RunParameters, ChoicesAcceptTheirNamesOnly) {
  int rows = 0;
  for (const RunParameter& r : kRunParameters) {
    if (r.kind != ParamKind::Choice) continue;
    ++rows;
    for (Spelling s : {Spelling::Cli, Spelling::Node}) {
      ASSERT_FALSE(choicesOf(r.id, s).empty()) << r.name;
      for (const std::string& c : choicesOf(r.id, s)) EXPECT_EQ(choiceRefusal(r.id, c, s), "") << r.name << " " << c;
      EXPECT_NE(choiceRefusal(r.id, "nonsense", s), "") << r.name;
      EXPECT_NE(choiceRefusal(r.id, "", s), "") << r.name;
    }
    EXPECT_EQ(choiceRefusal(r.id, r.text), "") << r.name << ": the default is a choice";
  }
  EXPECT_EQ(rows, 6);
  EXPECT_EQ(choiceRefusal(RunParam::berm, "tra3"), "--berm must be tri, tra1 or tra2, got 'tra3'");
  EXPECT_EQ(choiceRefusal(RunParam::scenario, "S7"), "--scenario must be S1, S2, S3, S4 or back-analysis, got 'S7'");
  // The node runs the study's scenarios only.
  EXPECT_EQ(choiceRefusal(RunParam::scenario, "back-analysis", Spelling::Node),
            "~scenario must be S1, S2, S3 or S4, got 'back-analysis'");
  EXPECT_EQ(choiceNames(RunParam::resolution, Spelling::Cli), resolutionNames());
}

TEST(RunParameters, InputFileMustBeARegularFile) {
  EXPECT_THROW(checkInputFile(RunParam::berm_file, "/nonexistent/x.berm", Spelling::Cli), std::invalid_argument);
  try {
    checkInputFile(RunParam::berm_file, "/tmp", Spelling::Node);
    ADD_FAILURE() << "a folder was taken";
  } catch (const std::invalid_argument& e) {
    EXPECT_EQ(std::string(e.what()), "~berm_file: '/tmp' is not a regular file");
  }
  EXPECT_NO_THROW(checkInputFile(RunParam::berm_file, BERM_SIM_SOURCE_DIR "/config/truck.yaml", Spelling::Cli));
}

TEST(RunParameters, ScenarioSpecAndBermDefaultsAreTheTables) {
  const ScenarioSpec s;
  EXPECT_EQ(s.speed_kmh, runDefault(RunParam::speed_kmh));
  EXPECT_FALSE(s.angle_deg.has_value());
  EXPECT_FALSE(s.c1_override.has_value());
  EXPECT_EQ(s.skid_ratio, runDefault(RunParam::skid_ratio));
  EXPECT_EQ(s.load_state, runDefaultText(RunParam::load));
  EXPECT_EQ(s.resolution, runDefaultText(RunParam::resolution));
  EXPECT_EQ(s.clearance_m, runDefault(RunParam::clearance));
  EXPECT_EQ(s.max_time_s, runDefault(RunParam::max_time));
  EXPECT_EQ(s.sleep_speed, runDefault(RunParam::sleep_speed));
  EXPECT_EQ(s.wake_margin_m, runDefault(RunParam::wake_margin));
  EXPECT_EQ(s.h, runDefault(RunParam::h));
  EXPECT_EQ(s.iterations, runDefault(RunParam::iterations));
  EXPECT_EQ(static_cast<double>(s.seed), runDefault(RunParam::seed));
  EXPECT_EQ(s.threads, runDefault(RunParam::threads));
  EXPECT_FALSE(s.impact_holds_compliant);  // impact_joints "free"
  EXPECT_STREQ(runDefaultText(RunParam::impact_joints), "free");
  EXPECT_TRUE(s.impact_onset_only);  // impacts "onset" (2026-12-25, docs/fidelity.md ablation g)
  EXPECT_STREQ(runDefaultText(RunParam::impacts), "onset");
  EXPECT_EQ(BermGeometry().batter_deg, runDefault(RunParam::batter_deg));
  EXPECT_EQ(std::string(runDefaultText(RunParam::scenario)), scenarioName(s.scenario));
  // The values the table's old literals had (behaviour kept, issue #31).
  EXPECT_EQ(runDefault(RunParam::speed_kmh), 20.0);
  EXPECT_EQ(nodeDefault(RunParam::speed_kmh), 30.0);
  EXPECT_EQ(runDefault(RunParam::h), 1e-3);
  // 50 since 2026-12-25 (the calibrations' sweep cap; docs/fidelity.md "Solver parity").
  EXPECT_EQ(runDefault(RunParam::iterations), 50.0);
}

TEST(RunParameters, SweepDefaultsAreTheTables) {
  const SweepSpec s;
  EXPECT_EQ(s.resolution, runDefaultText(RunParam::resolution));
  EXPECT_EQ(s.max_time_s, runDefault(RunParam::max_time));
  EXPECT_EQ(s.threads_per_run, runDefault(RunParam::threads));
  ASSERT_EQ(s.seeds.size(), 1u);
  EXPECT_EQ(static_cast<double>(s.seeds[0]), runDefault(RunParam::seed));
  EXPECT_EQ(s.length_m, 0.0);  // unset: the scenario's
  EXPECT_NE(runParameter(RunParam::length).unset_doc, nullptr);
  const SweepConfig c;
  EXPECT_EQ(c.height_m, runDefault(RunParam::height));
  EXPECT_EQ(static_cast<double>(c.seed), runDefault(RunParam::seed));
  // Every option sweep takes from the table is one SweepSpec has.
  for (const RunParameter& r : kRunParameters)
    if (r.uses & kUseSweep)
      EXPECT_TRUE(r.id == RunParam::resolution || r.id == RunParam::length || r.id == RunParam::max_time ||
                  r.id == RunParam::threads || r.id == RunParam::seed)
          << r.name;
  // The values the literals had (behaviour kept).
  EXPECT_EQ(s.resolution, "coarse");
  EXPECT_EQ(s.max_time_s, 20.0);
  EXPECT_EQ(s.threads_per_run, 1);
  EXPECT_EQ(s.seeds[0], 1u);
  EXPECT_EQ(BermGeometry().batter_deg, 40.0);
}

TEST(RunParameters, OnlySpeedHasANodeDefaultOfItsOwn) {
  for (const RunParameter& r : kRunParameters) {
    if (!(r.uses & kUseNode) || !numeric(r)) continue;
    if (r.id == RunParam::speed_kmh) continue;
    EXPECT_EQ(nodeDefault(r.id), runDefault(r.id)) << r.name;
  }
}

TEST(RunParameters, NodeUnsetSpellings) {
  EXPECT_FALSE(fromNodeValue(RunParam::top_width, -1.0));
  EXPECT_FALSE(fromNodeValue(RunParam::top_width, -0.5));
  EXPECT_EQ(fromNodeValue(RunParam::top_width, 0.0), 0.0);  // a triangle's 0 can be asked
  EXPECT_FALSE(fromNodeValue(RunParam::angle_deg, -1.0));
  EXPECT_EQ(fromNodeValue(RunParam::angle_deg, 0.0), 0.0);
  EXPECT_FALSE(fromNodeValue(RunParam::length, 0.0));
  EXPECT_EQ(fromNodeValue(RunParam::length, -3.0), -3.0);  // refused by the check, not unset
  EXPECT_EQ(fromNodeValue(RunParam::height, 0.0), 0.0);
  for (RunParam p : {RunParam::top_width, RunParam::angle_deg, RunParam::length}) {
    EXPECT_FALSE(fromNodeValue(p, toNodeValue(p, std::nullopt))) << runParameter(p).name;
    EXPECT_EQ(fromNodeValue(p, toNodeValue(p, 7.0)), 7.0) << runParameter(p).name;
  }
  EXPECT_EQ(toNodeValue(RunParam::top_width, std::nullopt), -1.0);
  EXPECT_EQ(toNodeValue(RunParam::length, std::nullopt), 0.0);
}

TEST(RunParameters, NamesAndSpellings) {
  std::set<std::string> names, clis;
  for (const RunParameter& r : kRunParameters) {
    EXPECT_TRUE(names.insert(r.name).second) << r.name;
    EXPECT_TRUE(clis.insert(r.cli).second) << r.cli;
    // The command line's spelling is the name with '-' for '_'.
    std::string dashed = r.name;
    for (char& c : dashed)
      if (c == '_') c = '-';
    EXPECT_EQ(std::string(r.cli), "--" + dashed) << r.name;
    EXPECT_EQ(findRunParameter(r.cli), &r);
    EXPECT_EQ(findRunParameter(r.name), &r);
    EXPECT_EQ(findRunParameter(dashed), &r);
    EXPECT_EQ(paramName(r.id, Spelling::Node), std::string("~") + r.name);
    EXPECT_NE(std::string(r.doc), "") << r.name;
    EXPECT_NE(r.uses, 0u) << r.name;
  }
  EXPECT_EQ(findRunParameter("sped-kmh"), nullptr);
  EXPECT_EQ(findRunParameter("out"), nullptr);
}

TEST(RunParameters, HelpListsEveryRunOptionWithItsRangeAndDefault) {
  const std::string help = runOptionsHelp();
  for (const RunParameter& r : kRunParameters) {
    if (!(r.uses & kUseRun)) continue;
    EXPECT_NE(help.find(std::string("  ") + r.cli + " "), std::string::npos) << r.cli;
    if (numeric(r)) EXPECT_NE(help.find(rangeText(r.id)), std::string::npos) << r.cli;
  }
  EXPECT_NE(help.find("--height M         berm height H, in (0, 10] m; default 2\n"), std::string::npos) << help;
  for (std::size_t b = 0, e; b < help.size(); b = e + 1) {
    e = help.find('\n', b);
    EXPECT_LE(e - b, 86u) << help.substr(b, e - b);
  }
}

TEST(RunParameters, MarkdownHasARowPerParameterOfTheCaller) {
  const std::string cli = runParametersMarkdown(Spelling::Cli), ros = runParametersMarkdown(Spelling::Node);
  for (const RunParameter& r : kRunParameters) {
    EXPECT_NE(cli.find(std::string("| `") + r.cli + "` | `" + r.name + "` |"), std::string::npos) << r.name;
    EXPECT_EQ(ros.find(std::string("| `") + r.name + "` |") != std::string::npos, (r.uses & kUseNode) != 0) << r.name;
  }
  EXPECT_NE(ros.find("| `top_width` | launch arg | number | `-1`: the geometry's"), std::string::npos) << ros;
  EXPECT_NE(ros.find("| `speed_kmh` | launch arg | number | `30` |"), std::string::npos) << ros;
  EXPECT_NE(cli.find("| `--speed-kmh` | `speed_kmh` | number | `20` |"), std::string::npos) << cli;
}

TEST(RunParameters, SweepHelpHasTheSharedOptionsOnly) {
  const std::string help = runOptionsHelp(kUseSweep);
  for (const RunParameter& r : kRunParameters)
    EXPECT_EQ(help.find(std::string("  ") + r.cli + " ") != std::string::npos, (r.uses & kUseSweep) != 0) << r.cli;
  EXPECT_NE(help.find("  --threads N        solver threads, an integer in [1, 256]; default 1\n"),
            std::string::npos)
      << help;
  // run's note on the presets points at run's RESOLUTION section.
  EXPECT_EQ(help.find("RESOLUTION"), std::string::npos) << help;
  EXPECT_NE(runOptionsHelp(kUseRun).find("RESOLUTION"), std::string::npos);
}

TEST(RunParameters, LaunchArgDocsStateRangeUnitAndUnset) {
  for (const RunParameter& r : kRunParameters) {
    if (!(r.uses & kUseLaunchArg)) continue;
    const std::string doc = launchArgDoc(r.id);
    EXPECT_NE(doc.find(r.doc), std::string::npos) << r.name;
    if (numeric(r)) EXPECT_NE(doc.find(rangeText(r.id)), std::string::npos) << r.name;
    if (r.unset_doc) EXPECT_NE(doc.find(r.unset_doc), std::string::npos) << r.name;
  }
  EXPECT_EQ(launchArgDoc(RunParam::height), "berm height H, in (0, 10] m");
  EXPECT_EQ(launchArgDoc(RunParam::length),
            "berm length, in [5, 200] m; 0: the scenario's, 30 m for S1/S2, 60 m for S3/S4");
  EXPECT_EQ(launchArgDoc(RunParam::top_width),
            "berm top width B, in [0, 20] m; negative: the geometry's, 0, 1, 2 m for tri, tra1, tra2");
}
