// The JSON berm_sim writes (result.json, the validation lines, sweep.json,
// render-bag's line): built as nlohmann::ordered_json (its keys keep the
// order they are set in) and printed on one line by jsonLine.
#pragma once

#include <string>

#include <nlohmann/json.hpp>

namespace berm_sim {

/// A JSON value whose object keys keep their insertion order.
using Json = nlohmann::ordered_json;

/// `j` on one line in berm_sim's layout: `{"key": value, "k2": [1, 2]}`
/// (": " after a key, ", " between items). Strings as jsonString writes them
/// (every control character as \uXXXX, other bytes as they are), integers as
/// integers, other numbers in the shortest form that reads back as the same
/// double (30, 0.5, 1e-05), and a number that is not finite as null.
std::string jsonLine(const Json& j);

/// `v` rounded to `digits` significant digits (what printf's %.*g prints);
/// null when `v` is not finite.
Json jsonSig(double v, int digits = 6);

/// `v` rounded to `decimals` decimals (what printf's %.*f prints); null when
/// `v` is not finite.
Json jsonFixed(double v, int decimals);

}  // namespace berm_sim
