// The JSON berm_sim writes on one line (json_line.h).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

#include "berm_sim/assets/json_line.h"

using berm_sim::Json;
using berm_sim::jsonFixed;
using berm_sim::jsonLine;
using berm_sim::jsonSig;

TEST(JsonLine, KeepsKeyOrderAndBermSimsLayout) {
  Json j;
  j["scenario"] = "S2";
  j["berm"] = "Tri";
  j["stopped"] = true;
  j["passed_c2"] = nullptr;
  j["particles"] = std::size_t{2493};
  j["seeds"] = std::vector<std::uint64_t>{1, 2, 9000000000000000ull};
  j["final_pose"] = Json{{"x_m", -5.5}, {"y_m", 0.25}};
  j["empty"] = Json::object();
  j["none"] = Json::array();
  EXPECT_EQ(jsonLine(j),
            "{\"scenario\": \"S2\", \"berm\": \"Tri\", \"stopped\": true, \"passed_c2\": null, \"particles\": 2493, "
            "\"seeds\": [1, 2, 9000000000000000], \"final_pose\": {\"x_m\": -5.5, \"y_m\": 0.25}, \"empty\": {}, "
            "\"none\": []}");
}

TEST(JsonLine, NumbersAsPrintfRoundsThemAndNullWhenNotFinite) {
  EXPECT_EQ(jsonLine(jsonSig(20.0)), "20");  // as %g: a whole number without ".0"
  EXPECT_EQ(jsonLine(jsonSig(4.767011234)), "4.76701");
  EXPECT_EQ(jsonLine(jsonSig(1e-5)), "1e-05");
  EXPECT_EQ(jsonLine(jsonSig(0.000253, 2)), "0.00025");
  EXPECT_EQ(jsonLine(jsonFixed(0.5, 3)), "0.5");
  EXPECT_EQ(jsonLine(jsonFixed(44.8567, 2)), "44.86");
  EXPECT_EQ(jsonLine(jsonSig(NAN)), "null");
  EXPECT_EQ(jsonLine(jsonFixed(INFINITY, 2)), "null");
  EXPECT_EQ(jsonLine(Json(NAN)), "null");  // an unrounded NaN too
  EXPECT_EQ(jsonLine(Json(0.1)), "0.1");   // the shortest form that reads back
  EXPECT_EQ(jsonLine(Json(-3)), "-3");
}

TEST(JsonLine, StringsAreEscapedAsJsonStringDoes) {
  Json j;
  j[std::string("k\"ey")] = std::string("Tri\x01\ttab\nline\"q\\b\x1f\x7f");
  EXPECT_EQ(jsonLine(j), "{\"k\\\"ey\": \"Tri\\u0001\\u0009tab\\u000aline\\\"q\\\\b\\u001f\\u007f\"}");
  // What it writes parses back to the same value.
  EXPECT_EQ(Json::parse(jsonLine(j)), j);
}
