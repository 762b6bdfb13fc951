// Helpers shared by the berm_sim commands (argument parsing, usage errors).
#pragma once

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>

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

}  // namespace berm_sim::cli
