// `berm_sim help-params`: the run parameters' table (run_parameters.h) as
// the docs and the tests read it.
#include <cstdio>
#include <string>

#include "berm_sim/study/run_parameters.h"
#include "cli.h"
#include "commands.h"

namespace berm_sim {

namespace {

const char* kHelpParamsUsage =
    "usage: berm_sim help-params [--options run|sweep | --markdown cli|ros |\n"
    "                             --node-defaults | --launch-args]\n"
    "\n"
    "The run parameters' table (include/berm_sim/study/run_parameters.h), the one\n"
    "statement of every parameter berm_sim run, berm_sim sweep and berm_sim_node take.\n"
    "  (no option)        run's option lines, as berm_sim run --help lists them\n"
    "  --options C        the option lines C's --help takes from the table (run: all of\n"
    "                     run's; sweep: those sweep shares with run)\n"
    "  --markdown cli     the table of docs/cli.md (run and sweep options)\n"
    "  --markdown ros     the table of docs/ros.md (the node's parameters)\n"
    "  --node-defaults    per node parameter: name, its default as the node spells it\n"
    "                     (-1 or 0 for unset), and where the launch sets it (launch arg\n"
    "                     or config/berm_sim_node.yaml); for the docs test\n"
    "  --launch-args      the <arg> lines of launch/scenario.launch's run parameters\n"
    "                     (name, default, doc), as the docs test checks them\n"
    "  -h, --help         this text\n";

std::string nodeDefaultWire(const RunParameter& r) {
  if (r.kind == ParamKind::Choice || r.kind == ParamKind::Path) return r.text;
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.17g", r.unset_doc ? toNodeValue(r.id, std::nullopt) : nodeDefault(r.id));
  return buf;
}

std::string xmlEscaped(const std::string& s) {
  std::string out;
  for (char c : s) {
    if (c == '&') out += "&amp;";
    else if (c == '<') out += "&lt;";
    else if (c == '>') out += "&gt;";
    else if (c == '"') out += "&quot;";
    else out += c;
  }
  return out;
}

void printLaunchArgs() {
  for (const RunParameter& r : kRunParameters)
    if (r.uses & kUseLaunchArg)
      std::printf("  <arg name=\"%s\" default=\"%s\" doc=\"%s\"/>\n", r.name, xmlEscaped(nodeDefaultWire(r)).c_str(),
                  xmlEscaped(launchArgDoc(r.id)).c_str());
}

}  // namespace

int helpParamsCommand(int argc, char** argv) {
  std::string markdown, options;
  bool node_defaults = false, launch_args = false;
  if (!cli::parseOptions(argc, argv, kHelpParamsUsage, {"node-defaults", "launch-args"},
                         [&](const std::string& n, const std::string& v) {
        if (n == "markdown" && (v == "cli" || v == "ros")) markdown = v;
        else if (n == "markdown") cli::usageError("--markdown must be cli or ros, got '" + v + "'", kHelpParamsUsage);
        else if (n == "options" && (v == "run" || v == "sweep")) options = v;
        else if (n == "options") cli::usageError("--options must be run or sweep, got '" + v + "'", kHelpParamsUsage);
        else if (n == "node-defaults" || n == "node_defaults") node_defaults = cli::parseBool(n, v, kHelpParamsUsage);
        else if (n == "launch-args" || n == "launch_args") launch_args = cli::parseBool(n, v, kHelpParamsUsage);
        else cli::usageError("unknown option '--" + n + "'", kHelpParamsUsage);
      }))
    return 0;
  if (node_defaults) {
    for (const RunParameter& r : kRunParameters)
      if (r.uses & kUseNode)
        std::printf("%s\t%s\t%s\n", r.name, nodeDefaultWire(r).c_str(), (r.uses & kUseLaunchArg) ? "launch" : "yaml");
  } else if (launch_args) {
    printLaunchArgs();
  } else if (!markdown.empty()) {
    std::fputs(runParametersMarkdown(markdown == "cli" ? Spelling::Cli : Spelling::Node).c_str(), stdout);
  } else {
    std::fputs(runOptionsHelp(options == "sweep" ? kUseSweep : kUseRun).c_str(), stdout);
  }
  return 0;
}

}  // namespace berm_sim
