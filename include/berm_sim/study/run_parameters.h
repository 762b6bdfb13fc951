// The run parameters: one table of every parameter of a truck-berm run that
// `berm_sim run`, `berm_sim sweep` and berm_sim_node take (issue #31, item
// 4b; gazebo_ros's Physics.cfg and MuJoCo's option tables are the models).
// Each row is the one statement of the parameter's name (the node's ~name
// and the YAML key of --file), its command-line spelling, kind, default,
// range, unit and doc; from the table come the CLI's option parsing and
// range checks, `berm_sim run --help`'s option list, the node's defaults and
// checks, ScenarioSpec's, SweepSpec's and BermGeometry::batter_deg's
// defaults, `berm_sim sweep --help`'s lines of the options it shares, the
// parameter tables of docs/cli.md and docs/ros.md (`berm_sim help-params
// --markdown cli|ros`) and the doc strings of launch/scenario.launch's args
// (`berm_sim help-params --launch-args`), kept in step by the test
// docs.run_parameters.
//
// "Unset" (the scenario's, the geometry's default) is std::nullopt
// everywhere in C++ (ScenarioSpec, the options and parameter structs). The
// node's parameters and the ROS messages keep their wire format, where a
// number that is unset is spelled as the row's node_unset says (negative or
// 0); fromNodeValue / toNodeValue convert at that boundary.
#pragma once

#include <cstddef>
#include <limits>
#include <optional>
#include <string>
#include <vector>

namespace berm_sim {

/// The run parameters, in the table's order (kRunParameters).
enum class RunParam {
  scenario,
  berm,
  height,
  top_width,
  batter_deg,
  length,
  speed_kmh,
  angle_deg,
  skid_ratio,
  load,
  resolution,
  berm_file,
  save_berm,
  clearance,
  max_time,
  sleep_speed,
  wake_margin,
  seed,
  h,
  iterations,
  active_set,
  threads,
  fixed_threads,
  truck_config,
  impact_joints,
  impacts,
};

enum class ParamKind {
  Number,   // a finite real number
  Integer,  // a whole number
  Seed,     // a decimal integer in [0, 9e15] (digits only)
  Choice,   // one of a list of names
  Path,     // a file
  Flag,     // a boolean
};

/// Who takes the parameter (bits of RunParameter::uses).
enum ParamUse : unsigned {
  kUseRun = 1u,    // berm_sim run (and its --file)
  kUseSweep = 2u,  // berm_sim sweep, the same option (and its --file)
  kUseNode = 4u,   // berm_sim_node's ~parameter (from config/berm_sim_node.yaml, unless kUseLaunchArg)
  kUseLaunchArg = 8u,  // also an arg of launch/scenario.launch, of the same name
};

/// How a caller spells a parameter in its messages.
enum class Spelling {
  Cli,   // --speed-kmh
  Node,  // ~speed_kmh
};

/// Where a choice's names come from.
enum class ChoiceSource {
  None,
  Literal,      // RunParameter::choices, '|'-separated
  Scenarios,    // kScenarioTable (the node: the study's S1-S4 only)
  Resolutions,  // kResolutionPresets
};

/// How the node's parameters and the ROS requests spell "unset" for the
/// parameter (docs/ros.md; the wire format the messages keep).
enum class NodeUnset {
  None,      // always set
  Negative,  // a negative value: unset (the launch's default: -1)
  Zero,      // 0: unset
};

/// A range [lo, hi], each end inclusive unless marked open.
struct ParamRange {
  double lo = 0.0, hi = 0.0;
  bool lo_open = false, hi_open = false;
};

struct RunParameter {
  RunParam id = RunParam::scenario;
  const char* name = "";     // canonical, snake_case: the node's ~name, the YAML key
  const char* cli = "";      // the command line's option, e.g. "--speed-kmh"
  const char* metavar = "";  // in --help, e.g. "V"
  ParamKind kind = ParamKind::Number;
  unsigned uses = 0;         // ParamUse bits
  /// The default of a Number, Integer, Seed or Flag (0/1); unused when
  /// unset_doc is set.
  double value = 0.0;
  /// The default of a Choice or Path ("" for a path: none).
  const char* text = "";
  /// Not null: the default is "unset", and this says what then applies.
  const char* unset_doc = nullptr;
  /// The node's default where it differs from the command line's (NaN: the same).
  double node_value = std::numeric_limits<double>::quiet_NaN();
  NodeUnset node_unset = NodeUnset::None;
  ParamRange range;     // Number, Integer, Seed
  const char* unit = "";
  ChoiceSource choice_source = ChoiceSource::None;
  const char* choices = "";  // ChoiceSource::Literal
  const char* doc = "";      // one line
  const char* help_note = "";  // appended in berm_sim run --help only
};

namespace run_param_rows {

constexpr unsigned kRunSweepNode = kUseRun | kUseSweep | kUseNode | kUseLaunchArg;
constexpr unsigned kRunNode = kUseRun | kUseNode | kUseLaunchArg;
constexpr unsigned kRunNodeYaml = kUseRun | kUseNode;  // the node's from config/berm_sim_node.yaml

constexpr RunParameter row(RunParam id, const char* name, const char* cli, const char* metavar, ParamKind kind,
                           unsigned uses) {
  RunParameter p;
  p.id = id;
  p.name = name;
  p.cli = cli;
  p.metavar = metavar;
  p.kind = kind;
  p.uses = uses;
  return p;
}

constexpr RunParameter number(RunParam id, const char* name, const char* cli, const char* metavar, unsigned uses,
                              double def, ParamRange range, const char* unit, const char* doc) {
  RunParameter p = row(id, name, cli, metavar, ParamKind::Number, uses);
  p.value = def;
  p.range = range;
  p.unit = unit;
  p.doc = doc;
  return p;
}

constexpr RunParameter integer(RunParam id, const char* name, const char* cli, const char* metavar, unsigned uses,
                               double def, ParamRange range, const char* doc) {
  RunParameter p = number(id, name, cli, metavar, uses, def, range, "", doc);
  p.kind = ParamKind::Integer;
  return p;
}

constexpr RunParameter unsetNumber(RunParam id, const char* name, const char* cli, const char* metavar,
                                   unsigned uses, const char* unset_doc, NodeUnset node_unset, ParamRange range,
                                   const char* unit, const char* doc) {
  RunParameter p = number(id, name, cli, metavar, uses, 0.0, range, unit, doc);
  p.unset_doc = unset_doc;
  p.node_unset = node_unset;
  return p;
}

constexpr RunParameter choice(RunParam id, const char* name, const char* cli, const char* metavar, unsigned uses,
                              const char* def, ChoiceSource source, const char* choices, const char* doc) {
  RunParameter p = row(id, name, cli, metavar, ParamKind::Choice, uses);
  p.text = def;
  p.choice_source = source;
  p.choices = choices;
  p.doc = doc;
  return p;
}

constexpr RunParameter path(RunParam id, const char* name, const char* cli, unsigned uses, const char* unset_doc,
                            const char* doc) {
  RunParameter p = row(id, name, cli, "FILE", ParamKind::Path, uses);
  p.unset_doc = unset_doc;
  p.doc = doc;
  return p;
}

constexpr RunParameter withNodeDefault(RunParameter p, double v) {
  p.node_value = v;
  return p;
}

constexpr RunParameter withHelpNote(RunParameter p, const char* note) {
  p.help_note = note;
  return p;
}

constexpr ParamRange closed(double lo, double hi) { return {lo, hi, false, false}; }
constexpr ParamRange leftOpen(double lo, double hi) { return {lo, hi, true, false}; }
constexpr ParamRange open(double lo, double hi) { return {lo, hi, true, true}; }

}  // namespace run_param_rows

/// The table. Where `berm_sim run` and the node disagreed before the table
/// (issue #31), the command line's bound was kept (h: [1e-5, 1e-2] s, the
/// node's was (0, 0.01]); the node's default speed (30 km/h, the launch's
/// and `make demo`'s run) stays the one stated difference (node_value).
inline constexpr RunParameter kRunParameters[] = {
    run_param_rows::choice(RunParam::scenario, "scenario", "--scenario", "S", run_param_rows::kRunNode, "S2",
                           ChoiceSource::Scenarios, "",
                           "the scenario: S1 reversing, S2 head-on, S3 shallow angle, S4 skidding"),
    run_param_rows::choice(RunParam::berm, "berm", "--berm", "T", run_param_rows::kRunNode, "tri",
                           ChoiceSource::Literal, "tri|tra1|tra2", "berm geometry (model.md Table 8)"),
    run_param_rows::number(RunParam::height, "height", "--height", "M", run_param_rows::kRunNode, 2.0,
                           run_param_rows::leftOpen(0.0, 10.0), "m", "berm height H"),
    run_param_rows::unsetNumber(RunParam::top_width, "top_width", "--top-width", "M", run_param_rows::kRunNode,
                                "the geometry's, 0, 1, 2 m for tri, tra1, tra2", NodeUnset::Negative,
                                run_param_rows::closed(0.0, 20.0), "m", "berm top width B"),
    run_param_rows::number(RunParam::batter_deg, "batter_deg", "--batter-deg", "D", kUseRun, 40.0,
                           run_param_rows::open(5.0, 85.0), "deg", "mould batter angle"),
    run_param_rows::unsetNumber(RunParam::length, "length", "--length", "M", run_param_rows::kRunSweepNode,
                                "the scenario's, 30 m for S1/S2, 60 m for S3/S4", NodeUnset::Zero,
                                run_param_rows::closed(5.0, 200.0), "m", "berm length"),
    run_param_rows::withNodeDefault(
        run_param_rows::number(RunParam::speed_kmh, "speed_kmh", "--speed-kmh", "V", run_param_rows::kRunNode, 20.0,
                               run_param_rows::leftOpen(0.0, 200.0), "km/h", "approach speed"),
        30.0),
    run_param_rows::unsetNumber(RunParam::angle_deg, "angle_deg", "--angle-deg", "B", run_param_rows::kRunNode,
                                "the scenario's, 90 for S1/S2, 30 for S3, 0 for S4", NodeUnset::Negative,
                                run_param_rows::closed(0.0, 90.0), "deg",
                                "approach angle beta between the berm's axis and the travel"),
    run_param_rows::number(RunParam::skid_ratio, "skid_ratio", "--skid-ratio", "S", kUseRun, 0.5,
                           run_param_rows::open(0.0, 1.0), "", "S4: the share of the speed toward the berm"),
    run_param_rows::choice(RunParam::load, "load", "--load", "L", run_param_rows::kRunNode, "loaded",
                           ChoiceSource::Literal, "loaded|empty", "the truck's load"),
    run_param_rows::withHelpNote(
        run_param_rows::choice(RunParam::resolution, "resolution", "--resolution", "R", run_param_rows::kRunSweepNode,
                               "coarse", ChoiceSource::Resolutions, "",
                               "the berm's PSD: the study's scaled by 2 for coarse (1/8 of the particles, quick), "
                               "1.4 for medium (about 1/3), 1 for full"),
        "measured against full on the back analysis and on S1 (docs/fidelity.md): see RESOLUTION below"),
    run_param_rows::path(RunParam::berm_file, "berm_file", "--berm-file", run_param_rows::kRunNode, "none (the berm is generated)",
                         "a saved berm (a regular file) to use instead of generating one; its geometry and PSD "
                         "scale, so its resolution, win"),
    run_param_rows::path(RunParam::save_berm, "save_berm", "--save-berm", kUseRun, "none",
                         "save the generated berm for reuse (with --berm-file)"),
    run_param_rows::number(RunParam::clearance, "clearance", "--clearance", "M", kUseRun, 0.5,
                           run_param_rows::closed(0.0, 20.0), "m",
                           "gap between the truck and the near toe at the start"),
    run_param_rows::number(RunParam::max_time, "max_time", "--max-time", "S", run_param_rows::kRunSweepNode, 20.0,
                           run_param_rows::leftOpen(0.0, 600.0), "s",
                           "simulated time limit after the release"),
    run_param_rows::number(RunParam::sleep_speed, "sleep_speed", "--sleep-speed", "V", kUseRun, 0.0,
                           run_param_rows::closed(0.0, 1.0), "m/s",
                           "rock slower than this for 50 ms, beyond the wake margin from the truck, sleeps "
                           "(frozen; 0: off; docs/physics.md \"Sleeping\")"),
    run_param_rows::number(RunParam::wake_margin, "wake_margin", "--wake-margin", "M", kUseRun, 3.0,
                           run_param_rows::closed(0.0, 100.0), "m", "rock within this of the truck's bounds stays awake"),
    [] {
      RunParameter p = run_param_rows::row(RunParam::seed, "seed", "--seed", "N", ParamKind::Seed,
                                           kUseRun | kUseSweep | kUseNode);
      p.value = 1.0;
      p.range = run_param_rows::closed(0.0, 9e15);
      p.doc = "berm sampling seed";
      return p;
    }(),
    run_param_rows::number(RunParam::h, "h", "--h", "S", run_param_rows::kRunNodeYaml, 1e-3,
                           run_param_rows::closed(1e-5, 1e-2), "s", "time step"),
    run_param_rows::integer(RunParam::iterations, "iterations", "--iterations", "N", run_param_rows::kRunNodeYaml, 50.0,
                            run_param_rows::closed(1.0, 10000.0), "most PGS sweeps per step"),
    run_param_rows::number(RunParam::active_set, "active_set", "--active-set", "V", run_param_rows::kRunNodeYaml, 1e-4,
                           run_param_rows::closed(0.0, 1.0), "m/s",
                           "active-set sweeps: after a step's first sweep only the rock contacts on particles whose "
                           "contacts changed by more than this in the sweep before are swept (0: every contact every "
                           "sweep; docs/physics.md \"Active-set sweeps\")"),
    run_param_rows::integer(RunParam::threads, "threads", "--threads", "N", run_param_rows::kRunSweepNode, 1.0,
                            run_param_rows::closed(1.0, 256.0), "solver threads"),
    [] {
      RunParameter p =
          run_param_rows::row(RunParam::fixed_threads, "fixed_threads", "--fixed-threads", "", ParamKind::Flag, kUseRun);
      p.doc = "every step on exactly --threads threads; off: a step may use fewer when that measures faster (a "
              "busy machine), with the same results for any thread count";
      return p;
    }(),
    run_param_rows::path(RunParam::truck_config, "truck_config", "--truck-config", kUseRun,
                         "the package's config/truck.yaml", "truck extension file"),
    run_param_rows::choice(RunParam::impact_joints, "impact_joints", "--impact-joints", "J", kUseRun, "free",
                           ChoiceSource::Literal, "free|held",
                           "free: the compliant joints (tyre locks, struts) take no impulse in the impact stage; "
                           "held: they are kept at velocity level there (docs/fidelity.md)"),
    run_param_rows::choice(RunParam::impacts, "impacts", "--impacts", "W", kUseRun, "onset", ChoiceSource::Literal,
                           "onset|all",
                           "which approaching contacts with the truck can be impacts: onset, only those that were "
                           "not pushing in the previous step; all, every approaching one (the rule before "
                           "2026-12-25; docs/fidelity.md, ablation g)"),
};

constexpr std::size_t kRunParameterCount = sizeof(kRunParameters) / sizeof(kRunParameters[0]);

constexpr bool runParametersInOrder() {
  for (std::size_t i = 0; i < kRunParameterCount; ++i)
    if (static_cast<std::size_t>(kRunParameters[i].id) != i) return false;
  return true;
}
static_assert(runParametersInOrder(), "kRunParameters: one row per RunParam, in the enum's order");

constexpr const RunParameter& runParameter(RunParam p) { return kRunParameters[static_cast<std::size_t>(p)]; }
/// A number's default (the command line's and ScenarioSpec's).
constexpr double runDefault(RunParam p) { return runParameter(p).value; }
/// A number's default on the node.
constexpr double nodeDefault(RunParam p) {
  const RunParameter& r = runParameter(p);
  return r.node_value == r.node_value ? r.node_value : r.value;
}
/// A choice's or path's default.
constexpr const char* runDefaultText(RunParam p) { return runParameter(p).text; }

/// The row of a name as `spelling` writes it ("--speed-kmh", "~speed_kmh"),
/// or as --file's YAML keys do ("speed_kmh", "speed-kmh"); nullptr if none.
const RunParameter* findRunParameter(const std::string& name);

/// "--height" or "~height".
std::string paramName(RunParam p, Spelling s);
/// "(0, 10] m", "[1, 256]" (a number's range with its unit).
std::string rangeText(RunParam p);
/// v within the row's range (and whole, for an Integer or Seed).
bool inRange(RunParam p, double v);
/// The check of a number: throws std::invalid_argument "--height must be in
/// (0, 10] m" ("~height ...", "... must be an integer in [1, 256]").
void checkRunParam(RunParam p, double v, Spelling s);
/// The same; unset passes.
void checkRunParam(RunParam p, const std::optional<double>& v, Spelling s);
/// The names a choice takes; the node takes the study's scenarios only.
std::vector<std::string> choicesOf(RunParam p, Spelling s);
/// The same as text: "tri, tra1 or tra2".
std::string choiceNames(RunParam p, Spelling s);
/// The check of a choice: throws std::invalid_argument "--berm must be tri,
/// tra1 or tra2, got 'x'".
void checkRunChoice(RunParam p, const std::string& v, Spelling s);
/// The check of a file to read (berm_file): exists and is a regular file
/// (stat, not open: opening a FIFO would wait for a writer). Throws
/// std::invalid_argument "--berm-file: cannot open 'x': No such file ...".
void checkInputFile(RunParam p, const std::string& file, Spelling s);

/// The node's number (a ~parameter, a request's field) as C++ holds it: the
/// row's node_unset spelling of "unset" gives std::nullopt.
std::optional<double> fromNodeValue(RunParam p, double v);
/// The other way: unset as the node spells it (-1 or 0).
double toNodeValue(RunParam p, const std::optional<double>& v);

/// The default as the docs and --help state it: "2", "S2", "unset (the
/// scenario's: ...)"; for the node its wire value ("-1: the geometry's ...").
std::string defaultText(RunParam p, Spelling s);
/// One option's lines in the --help of a command (kUseRun: berm_sim run,
/// kUseSweep: berm_sim sweep): "  --height M         berm height H, in
/// (0, 10] m; default 2" (wrapped at 84 columns; the help_note in run's only).
std::string runOptionHelp(unsigned command, RunParam p);
/// The option lines of the rows a command (kUseRun or kUseSweep) takes:
/// all of `berm_sim run --help`'s; those `berm_sim sweep --help` shares.
std::string runOptionsHelp(unsigned command = kUseRun);
/// The doc string of the parameter's arg in launch/scenario.launch (a
/// kUseLaunchArg row): its doc, range with unit or choices, and what the
/// node's "unset" (negative, 0, empty) means.
std::string launchArgDoc(RunParam p);
/// The Markdown table of the parameters a caller takes (Spelling::Cli: run
/// and sweep, docs/cli.md; Spelling::Node: the node, docs/ros.md).
std::string runParametersMarkdown(Spelling s);

}  // namespace berm_sim
