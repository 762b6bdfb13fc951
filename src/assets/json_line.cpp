#include "berm_sim/assets/json_line.h"

#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>

#include "berm_sim/assets/json_string.h"

namespace berm_sim {

namespace {

void appendNumber(std::string& o, double v) {
  if (!std::isfinite(v)) {
    o += "null";
    return;
  }
  char buf[32];
  const std::to_chars_result r = std::to_chars(buf, buf + sizeof buf, v);  // shortest round trip
  o.append(buf, r.ptr);
}

void append(std::string& o, const Json& j) {
  switch (j.type()) {
    case Json::value_t::object: {
      o += '{';
      bool first = true;
      for (auto it = j.begin(); it != j.end(); ++it) {
        if (!first) o += ", ";
        first = false;
        o += jsonString(it.key());
        o += ": ";
        append(o, it.value());
      }
      o += '}';
      return;
    }
    case Json::value_t::array: {
      o += '[';
      for (std::size_t i = 0; i < j.size(); ++i) {
        if (i) o += ", ";
        append(o, j[i]);
      }
      o += ']';
      return;
    }
    case Json::value_t::string:
      o += jsonString(j.get_ref<const std::string&>());
      return;
    case Json::value_t::boolean:
      o += j.get<bool>() ? "true" : "false";
      return;
    case Json::value_t::number_integer:
      o += std::to_string(j.get<std::int64_t>());
      return;
    case Json::value_t::number_unsigned:
      o += std::to_string(j.get<std::uint64_t>());
      return;
    case Json::value_t::number_float:
      appendNumber(o, j.get<double>());
      return;
    default:  // null, discarded; binary is never built
      o += "null";
      return;
  }
}

Json rounded(const char* fmt, int digits, double v) {
  if (!std::isfinite(v)) return nullptr;
  char buf[400];  // %.*f of the largest double: 309 digits and the decimals
  std::snprintf(buf, sizeof buf, fmt, digits, v);
  return std::strtod(buf, nullptr);
}

}  // namespace

std::string jsonLine(const Json& j) {
  std::string o;
  append(o, j);
  return o;
}

Json jsonSig(double v, int digits) { return rounded("%.*g", digits, v); }

Json jsonFixed(double v, int decimals) { return rounded("%.*f", decimals, v); }

}  // namespace berm_sim
