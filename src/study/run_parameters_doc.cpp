// The texts derived from the run parameters' table (run_parameters.h):
// the option lines of `berm_sim run --help` and `berm_sim sweep --help`, the
// Markdown tables of docs/cli.md and docs/ros.md and the doc strings of
// launch/scenario.launch's args.
#include <string>
#include <vector>

#include "berm_sim/study/run_parameters.h"

namespace berm_sim {

namespace {

constexpr std::size_t kHelpWidth = 84;   // the usage texts' widest lines
constexpr std::size_t kHelpIndent = 21;  // where an option's text starts
constexpr char kKeep = '\x01';

/// "(0, 10]" without the unit.
std::string bareRange(const RunParameter& r) {
  std::string t = rangeText(r.id);
  if (*r.unit) t.erase(t.size() - std::string(r.unit).size() - 1);
  return t;
}

/// The words of `text` from column `col` on, wrapped at kHelpWidth onto
/// lines indented by kHelpIndent; kKeep joins words that stay on one line.
std::string wrap(const std::string& text, std::size_t col) {
  std::string out, word;
  bool line_start = true;
  auto put = [&]() {
    if (word.empty()) return;
    if (!line_start && col + 1 + word.size() > kHelpWidth) {
      out += "\n" + std::string(kHelpIndent, ' ');
      col = kHelpIndent;
      line_start = true;
    }
    if (!line_start) {
      out += ' ';
      ++col;
    }
    for (char& c : word)
      if (c == kKeep) c = ' ';
    out += word;
    col += word.size();
    word.clear();
    line_start = false;
  };
  for (char c : text) {
    if (c == ' ') put();
    else word += c;
  }
  put();
  return out + "\n";
}

/// A range that --help does not break across lines.
std::string keptRange(RunParam p) {
  std::string t = rangeText(p);
  for (char& c : t)
    if (c == ' ') c = kKeep;
  return t;
}

std::string helpText(const RunParameter& r, unsigned command) {
  std::string t = r.doc;
  switch (r.kind) {
    case ParamKind::Number: t += ", in " + keptRange(r.id); break;
    case ParamKind::Integer:
    case ParamKind::Seed: t += ", an integer in " + keptRange(r.id); break;
    case ParamKind::Choice: t += "; one of " + choiceNames(r.id, Spelling::Cli); break;
    case ParamKind::Path:
    case ParamKind::Flag: break;
  }
  if (r.kind == ParamKind::Flag) t += "; default off";
  else if (r.unset_doc) t += std::string("; default ") + r.unset_doc;
  else t += "; default " + defaultText(r.id, Spelling::Cli);
  if (*r.help_note && command == kUseRun) t += std::string("; ") + r.help_note;
  return t;
}

std::string kindText(const RunParameter& r, Spelling s) {
  switch (r.kind) {
    case ParamKind::Number: return "number";
    case ParamKind::Integer: return "integer";
    case ParamKind::Seed: return "integer (digits only)";
    case ParamKind::Path: return "file";
    case ParamKind::Flag: return "flag";
    case ParamKind::Choice: {
      const std::vector<std::string> names = choicesOf(r.id, s);
      std::string out;
      for (std::size_t i = 0; i < names.size(); ++i)
        out += (i == 0 ? "" : i + 1 == names.size() ? " or " : ", ") + ("`" + names[i] + "`");
      return out;
    }
  }
  return "";
}

std::string cell(const std::string& s) { return s.empty() ? "" : "`" + s + "`"; }

}  // namespace

std::string runOptionHelp(unsigned command, RunParam p) {
  const RunParameter& r = runParameter(p);
  std::string opt = std::string("  ") + r.cli + (*r.metavar ? std::string(" ") + r.metavar : "");
  if (opt.size() + 2 > kHelpIndent) opt += "  ";
  else opt.resize(kHelpIndent, ' ');
  return opt + wrap(helpText(r, command), opt.size());
}

std::string runOptionsHelp(unsigned command) {
  std::string out;
  for (const RunParameter& r : kRunParameters)
    if (r.uses & command) out += runOptionHelp(command, r.id);
  return out;
}

std::string launchArgDoc(RunParam p) {
  const RunParameter& r = runParameter(p);
  std::string t = r.doc;
  switch (r.kind) {
    case ParamKind::Number: t += ", in " + rangeText(p); break;
    case ParamKind::Integer:
    case ParamKind::Seed: t += ", an integer in " + rangeText(p); break;
    case ParamKind::Choice: t += "; one of " + choiceNames(p, Spelling::Node); break;
    case ParamKind::Path: t = "optional, empty by default: " + t; break;
    case ParamKind::Flag: break;
  }
  if (r.unset_doc) {
    switch (r.node_unset) {
      case NodeUnset::Negative: t += std::string("; negative: ") + r.unset_doc; break;
      case NodeUnset::Zero: t += std::string("; 0: ") + r.unset_doc; break;
      case NodeUnset::None: t += std::string("; empty: ") + r.unset_doc; break;
    }
  }
  return t;
}

std::string runParametersMarkdown(Spelling s) {
  std::string out;
  if (s == Spelling::Cli) {
    out += "| option | `--file` key | value | default | range | unit | commands | |\n";
    out += "| --- | --- | --- | --- | --- | --- | --- | --- |\n";
  } else {
    out += "| parameter | set by | value | default | range | unit | |\n";
    out += "| --- | --- | --- | --- | --- | --- | --- |\n";
  }
  for (const RunParameter& r : kRunParameters) {
    const bool numeric = r.kind == ParamKind::Number || r.kind == ParamKind::Integer || r.kind == ParamKind::Seed;
    const std::string range = numeric ? bareRange(r) : "";
    std::string def = defaultText(r.id, s);
    if (r.kind == ParamKind::Path && r.unset_doc) def = r.unset_doc;
    else if (r.kind == ParamKind::Flag) def = "off";
    else if (!r.unset_doc) def = cell(def);
    else if (s == Spelling::Node && r.node_unset != NodeUnset::None)
      def = "`" + def.substr(0, def.find(':')) + "`" + def.substr(def.find(':'));
    if (s == Spelling::Cli) {
      if (!(r.uses & (kUseRun | kUseSweep))) continue;
      const std::string cmds = (r.uses & kUseRun) && (r.uses & kUseSweep) ? "run, sweep" : "run";
      out += "| `" + std::string(r.cli) + "` | `" + r.name + "` | " + kindText(r, s) + " | " + def + " | " + range +
             " | " + r.unit + " | " + cmds + " | " + r.doc + " |\n";
    } else {
      if (!(r.uses & kUseNode)) continue;
      const std::string by = (r.uses & kUseLaunchArg) ? "launch arg" : "`config/berm_sim_node.yaml`";
      out += "| `" + std::string(r.name) + "` | " + by + " | " + kindText(r, s) + " | " + def + " | " + range + " | " +
             r.unit + " | " + r.doc + " |\n";
    }
  }
  return out;
}

}  // namespace berm_sim
