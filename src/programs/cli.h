// Helpers shared by the berm_sim commands (argument parsing, usage errors).
#pragma once

#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <functional>
#include <initializer_list>
#include <optional>
#include <string>
#include <utility>

#include "berm_sim/assets/asset_error.h"
#include "berm_sim/assets/output_files.h"
#include "berm_sim/assets/yaml_util.h"
#include "berm_sim/study/run_parameters.h"

namespace berm_sim::cli {

#ifdef BERM_SIM_USAGE_ERRORS_THROW
/// What usageError throws in the fuzz target of the options
/// (test/fuzz/fuzz_run_options.cpp), which must not exit.
struct UsageError {
  std::string message;
};
#endif

/// Prints "berm_sim: <msg>", a blank line and the command's usage text to
/// stderr and exits with status 2 (built with BERM_SIM_USAGE_ERRORS_THROW:
/// throws UsageError instead).
[[noreturn]] inline void usageError(const std::string& msg, const char* usage) {
#ifdef BERM_SIM_USAGE_ERRORS_THROW
  (void)usage;
  throw UsageError{msg};
#else
  std::fprintf(stderr, "berm_sim: %s\n\n%s", msg.c_str(), usage);
  std::exit(2);
#endif
}

/// A finite number, or a usage error naming the option.
inline double parseNumber(const std::string& opt, const std::string& text, const char* usage) {
  char* end = nullptr;
  const double v = std::strtod(text.c_str(), &end);
  if (end == text.c_str() || *end != '\0' || !std::isfinite(v)) usageError(opt + ": not a number: '" + text + "'", usage);
  return v;
}

/// The largest seed the commands take: the seed's row (run_parameters.h),
/// 9e15, below 2^53, so that a seed survives the JSON and CSV files that
/// record it as a number.
constexpr std::uint64_t kMaxSeed = static_cast<std::uint64_t>(runParameter(RunParam::seed).range.hi);
static_assert(kMaxSeed == 9000000000000000ull && kMaxSeed < (1ull << 53), "kMaxSeed: 9e15, below 2^53");

/// A seed: a decimal integer in [0, kMaxSeed] (digits only: "1e30", "-1",
/// "2.5" and "0x10" are refused), or a usage error naming the option.
inline std::uint64_t parseSeed(const std::string& opt, const std::string& text, const char* usage) {
  std::uint64_t v = 0;
  const char* b = text.data();
  const char* e = b + text.size();
  const auto r = std::from_chars(b, e, v);
  if (text.empty() || text.find_first_not_of("0123456789") != std::string::npos || r.ec != std::errc() ||
      r.ptr != e || v > kMaxSeed)
    usageError(opt + " must be an integer in [0, " + std::to_string(kMaxSeed) + "], got '" + text + "'", usage);
  return v;
}

/// A boolean option's value (parseYamlBool: true/false, yes/no, on/off, 1/0,
/// ...), or a usage error naming the key and the value. A flag on the
/// command line arrives as "true"; other values come from --file.
inline bool parseBool(const std::string& key, const std::string& text, const char* usage) {
  const std::optional<bool> b = parseYamlBool(text);
  if (!b) usageError(key + " must be a boolean (true/false, yes/no, on/off, 1/0), got '" + text + "'", usage);
  return *b;
}

/// Before any work: `dir` (an option's output folder) can be written into
/// (checkWritableFolder: made if missing), or a usage error naming the option.
inline void requireWritableFolder(const std::string& opt, const std::string& dir, const char* usage) {
  try {
    checkWritableFolder(dir);
  } catch (const AssetError& e) {
    usageError(opt + ": " + e.what(), usage);
  }
}

/// Before any work: `file` (an option's output file) can be written
/// (checkWritableFile), or a usage error naming the option.
inline void requireWritableFile(const std::string& opt, const std::string& file, const char* usage) {
  try {
    checkWritableFile(file);
  } catch (const AssetError& e) {
    usageError(opt + ": " + e.what(), usage);
  }
}

/// The one option parser of the berm_sim commands: parses `berm_sim
/// <command> [ARG...] [--file F] [--name value | --flag]...`, first the YAML
/// map of --file (a list value joined with commas), then the command line,
/// which overrides it. `set(name, value)` takes each option (a flag named in
/// `flags` gets "true"; from --file any value, for the caller's parseBool);
/// `positional(arg)` each argument that does not start with "--", in order.
/// "--name" without its value and a stray argument (the overload without
/// `positional`) are usage errors. Returns false when -h/--help printed the
/// usage (the caller returns 0).
template <class Set, class Positional>
bool parseOptions(int argc, char** argv, const char* usage, std::initializer_list<const char*> flags, Set set,
                  Positional positional) {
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
    if (a.rfind("--", 0) != 0) {
      positional(a);
      continue;
    }
    const std::string name = a.substr(2);
    if (isFlag(name)) {
      set(name, "true");
      continue;
    }
    // The last argument: a flag of another command (`validate --json`) or a
    // misspelt one reads like an option without its value; say both.
    if (i + 1 >= argc) usageError(a + " needs a value, or is not an option of this command (see --help)", usage);
    const std::string v = argv[++i];
    if (name != "file") set(name, v);
  }
  return true;
}

/// parseOptions for a command without positional arguments.
template <class Set>
bool parseOptions(int argc, char** argv, const char* usage, std::initializer_list<const char*> flags, Set set) {
  return parseOptions(argc, argv, usage, flags, set,
                      [&](const std::string& a) { usageError("unexpected argument '" + a + "'", usage); });
}

/// An option's name as --file and the command line spell it, with '-' for '_'.
inline std::string optionName(std::string name) {
  for (char& c : name)
    if (c == '_') c = '-';
  return name;
}

}  // namespace berm_sim::cli
