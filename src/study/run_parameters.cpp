#include "berm_sim/study/run_parameters.h"

#include <sys/stat.h>

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <stdexcept>
#include <vector>

#include "berm_sim/study/scenario.h"

namespace berm_sim {

namespace {

/// A bound as the messages write it: 2, 0.5, 1e-5, 9e15 (no "e-05", no "e+15").
std::string fmtBound(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%g", v);
  std::string s = buf;
  const std::size_t e = s.find('e');
  if (e == std::string::npos) return s;
  std::string mant = s.substr(0, e), exp = s.substr(e + 1);
  std::string sign;
  if (exp[0] == '-' || exp[0] == '+') {
    if (exp[0] == '-') sign = "-";
    exp.erase(0, 1);
  }
  while (exp.size() > 1 && exp[0] == '0') exp.erase(0, 1);
  return mant + "e" + sign + exp;
}

}  // namespace

std::vector<std::string> choicesOf(RunParam p, Spelling s) {
  const RunParameter& r = runParameter(p);
  std::vector<std::string> out;
  switch (r.choice_source) {
    case ChoiceSource::Literal: {
      std::string item;
      for (const char* c = r.choices;; ++c) {
        if (*c == '|' || *c == '\0') {
          out.push_back(item);
          item.clear();
          if (*c == '\0') break;
        } else {
          item += *c;
        }
      }
      break;
    }
    case ChoiceSource::Scenarios:
      for (const ScenarioFacts& f : kScenarioTable)
        if (f.in_study || s == Spelling::Cli) out.push_back(f.name);
      break;
    case ChoiceSource::Resolutions:
      for (const ResolutionPreset& p : kResolutionPresets) out.push_back(p.name);
      break;
    case ChoiceSource::None:
      break;
  }
  return out;
}

namespace {

std::string joinOr(const std::vector<std::string>& items) {
  std::string out;
  for (std::size_t i = 0; i < items.size(); ++i)
    out += (i == 0 ? "" : i + 1 == items.size() ? " or " : ", ") + items[i];
  return out;
}

std::string normalised(std::string name) {
  if (name.rfind("--", 0) == 0) name.erase(0, 2);
  if (!name.empty() && name[0] == '~') name.erase(0, 1);
  for (char& c : name)
    if (c == '-') c = '_';
  return name;
}

}  // namespace

const RunParameter* findRunParameter(const std::string& name) {
  const std::string n = normalised(name);
  for (const RunParameter& r : kRunParameters)
    if (n == r.name || n == normalised(r.cli)) return &r;
  return nullptr;
}

std::string paramName(RunParam p, Spelling s) {
  const RunParameter& r = runParameter(p);
  return s == Spelling::Cli ? std::string(r.cli) : "~" + std::string(r.name);
}

std::string rangeText(RunParam p) {
  const RunParameter& r = runParameter(p);
  std::string t = std::string(r.range.lo_open ? "(" : "[") + fmtBound(r.range.lo) + ", " + fmtBound(r.range.hi) +
                  (r.range.hi_open ? ")" : "]");
  if (*r.unit) t += std::string(" ") + r.unit;
  return t;
}

bool inRange(RunParam p, double v) {
  const RunParameter& r = runParameter(p);
  const bool lo = r.range.lo_open ? v > r.range.lo : v >= r.range.lo;
  const bool hi = r.range.hi_open ? v < r.range.hi : v <= r.range.hi;
  const bool whole = r.kind == ParamKind::Number || v == std::floor(v);
  return lo && hi && whole;  // NaN fails both ends
}

void checkRunParam(RunParam p, double v, Spelling s) {
  if (inRange(p, v)) return;
  const RunParameter& r = runParameter(p);
  const char* what = r.kind == ParamKind::Number ? " must be in " : " must be an integer in ";
  throw std::invalid_argument(paramName(p, s) + what + rangeText(p));
}

void checkRunParam(RunParam p, const std::optional<double>& v, Spelling s) {
  if (v) checkRunParam(p, *v, s);
}

std::string choiceNames(RunParam p, Spelling s) { return joinOr(choicesOf(p, s)); }

void checkRunChoice(RunParam p, const std::string& v, Spelling s) {
  for (const std::string& c : choicesOf(p, s))
    if (v == c) return;
  throw std::invalid_argument(paramName(p, s) + " must be " + choiceNames(p, s) + ", got '" + v + "'");
}

void checkInputFile(RunParam p, const std::string& file, Spelling s) {
  struct stat st;
  if (::stat(file.c_str(), &st) != 0)
    throw std::invalid_argument(paramName(p, s) + ": cannot open '" + file + "': " + std::strerror(errno));
  if (!S_ISREG(st.st_mode)) throw std::invalid_argument(paramName(p, s) + ": '" + file + "' is not a regular file");
}

std::optional<double> fromNodeValue(RunParam p, double v) {
  switch (runParameter(p).node_unset) {
    case NodeUnset::Negative:
      if (v < 0.0) return std::nullopt;
      break;
    case NodeUnset::Zero:
      if (v == 0.0) return std::nullopt;
      break;
    case NodeUnset::None:
      break;
  }
  return v;
}

double toNodeValue(RunParam p, const std::optional<double>& v) {
  if (v) return *v;
  return runParameter(p).node_unset == NodeUnset::Negative ? -1.0 : 0.0;
}

std::string defaultText(RunParam p, Spelling s) {
  const RunParameter& r = runParameter(p);
  if (r.kind == ParamKind::Choice) return r.text;
  if (r.kind == ParamKind::Flag) return r.value != 0.0 ? "true" : "false";
  if (r.unset_doc) {
    if (s == Spelling::Node && r.node_unset != NodeUnset::None)
      return fmtBound(toNodeValue(p, std::nullopt)) + ": " + r.unset_doc;
    return std::string("unset: ") + r.unset_doc;
  }
  if (r.kind == ParamKind::Path) return "";
  return fmtBound(s == Spelling::Node ? nodeDefault(p) : r.value);
}

}  // namespace berm_sim
