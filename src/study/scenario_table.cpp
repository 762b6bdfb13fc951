#include "berm_sim/study/scenario_table.h"

#include <iterator>
#include <stdexcept>

namespace berm_sim {

const ScenarioFacts& scenarioFacts(Scenario s) {
  for (const ScenarioFacts& f : kScenarioTable)
    if (f.id == s) return f;
  throw std::logic_error("scenarioFacts: a Scenario outside kScenarioTable");
}

const char* scenarioName(Scenario s) { return scenarioFacts(s).name; }

std::string scenarioNames(bool study_only) {
  std::string names, last;
  for (const ScenarioFacts& f : kScenarioTable) {
    if (study_only && !f.in_study) continue;
    if (!last.empty()) names += (names.empty() ? "" : ", ") + last;
    last = f.name;
  }
  return names.empty() ? last : names + " or " + last;
}

namespace {

const ScenarioFacts* findScenario(const std::string& name, bool study_only) {
  for (const ScenarioFacts& f : kScenarioTable)
    if (name == f.name && (f.in_study || !study_only)) return &f;
  return nullptr;
}

}  // namespace

bool isScenarioName(const std::string& name, bool study_only) { return findScenario(name, study_only) != nullptr; }

Scenario parseScenario(const std::string& name, bool study_only) {
  if (const ScenarioFacts* f = findScenario(name, study_only)) return f->id;
  throw std::invalid_argument("unknown scenario '" + name + "' (" + scenarioNames(study_only) + ")");
}

}  // namespace berm_sim
