// config/berm_sim.rviz (issue #6) is YAML that rviz can read, and shows what
// the README says, on the node's topics. (An unquoted "Name: a (b: c)" once
// made the whole file unreadable: rviz then silently started with an empty
// layout. scripts/rviz_snapshot shows it in rviz itself.)
#include <gtest/gtest.h>

#include <map>
#include <string>

#include "berm_sim/assets/yaml_util.h"

using berm_sim::YamlNode;

TEST(RvizConfig, IsYamlShowingTheNodeTopicsInTheWorldFrame) {
  const YamlNode cfg = YamlNode::loadFile(std::string(BERM_SIM_SOURCE_DIR) + "/config/berm_sim.rviz");
  const YamlNode vm = cfg.child("Visualization Manager");
  EXPECT_EQ(vm.child("Global Options").getString("Fixed Frame"), "world");
  std::map<std::string, YamlNode> by_class;
  for (const YamlNode& d : vm.child("Displays").items()) by_class.emplace(d.getString("Class"), d);
  for (const char* c : {"rviz/Grid", "rviz/RobotModel", "rviz/TF", "rviz/PointCloud2", "rviz/MarkerArray", "rviz/Image"})
    EXPECT_EQ(by_class.count(c), 1u) << c;
  ASSERT_EQ(by_class.count("rviz/PointCloud2"), 1u);
  const YamlNode cloud = by_class.at("rviz/PointCloud2");
  // Relative names: rviz runs in the node's namespace (scenario.launch), so
  // the config works under any node name (issue #29).
  EXPECT_EQ(cloud.getString("Topic"), "particles");
  EXPECT_EQ(cloud.getString("Channel Name"), "speed");  // coloured by speed
  EXPECT_TRUE(cloud.getBool("Enabled"));
  EXPECT_EQ(by_class.at("rviz/MarkerArray").getString("Marker Topic"), "berm");
  EXPECT_EQ(by_class.at("rviz/Image").getString("Image Topic"), "camera/image");
  EXPECT_EQ(by_class.at("rviz/RobotModel").getString("Robot Description"), "/robot_description");
  // rviz sizes the window only when all four are given.
  const YamlNode win = cfg.child("Window Geometry");
  for (const char* k : {"X", "Y", "Width", "Height"}) EXPECT_TRUE(win.has(k)) << k;
}
