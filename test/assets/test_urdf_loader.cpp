#include <gtest/gtest.h>

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <limits>
#include <thread>

#include "asset_test_util.h"
#include "berm_sim/assets/package_path.h"
#include "berm_sim/assets/robot_model.h"

namespace fs = std::filesystem;
using namespace berm_sim;
using berm_sim::test::dataPath;
using berm_sim::test::ScopedEnv;
using berm_sim::test::TempDir;
using berm_sim::test::throwsAssetError;

namespace {

constexpr double kTol = 1e-12;

// A minimal valid robot around `body` (the links and joints).
std::string robot(const std::string& body) {
  return "<?xml version=\"1.0\"?>\n<robot name=\"r\">\n" + body + "\n</robot>\n";
}

const char* kInertial =
    "<inertial><mass value=\"1\"/>"
    "<inertia ixx=\"1\" ixy=\"0\" ixz=\"0\" iyy=\"1\" iyz=\"0\" izz=\"1\"/></inertial>";

std::string linkWith(const std::string& name, const std::string& inner) {
  return "<link name=\"" + name + "\">" + inner + "</link>";
}

class UrdfLoader : public ::testing::Test {
 protected:
  // Resolution must not depend on the caller's environment.
  ScopedEnv env_{"ROS_PACKAGE_PATH", std::nullopt};
  void SetUp() override { setPackageFallbackRoot("berm_sim", BERM_SIM_SOURCE_DIR); }
  void TearDown() override { setPackageFallbackRoot("berm_sim", ""); }
};

}  // namespace

TEST_F(UrdfLoader, LoadsThreeLinkRobot) {
  const std::string file = dataPath("urdf/three_link.urdf");
  const RobotModel m = loadUrdf(file);
  EXPECT_EQ(m.name, "three_link");
  EXPECT_EQ(m.source, file);
  EXPECT_EQ(m.root_link, "base");
  ASSERT_EQ(m.links.size(), 4u);
  ASSERT_EQ(m.joints.size(), 3u);
  // depth-first order: joints[i] is the parent joint of links[i + 1]
  EXPECT_EQ(m.links[0].name, "base");
  EXPECT_EQ(m.links[1].name, "arm");
  EXPECT_EQ(m.links[2].name, "tool");
  EXPECT_EQ(m.links[3].name, "tool_tip");
  for (std::size_t i = 0; i < m.joints.size(); ++i) {
    EXPECT_EQ(m.joints[i].child, m.links[i + 1].name);
    EXPECT_EQ(m.links[i + 1].parent_joint, m.joints[i].name);
  }
  EXPECT_EQ(m.links[0].parent_joint, "");
  EXPECT_EQ(m.links[0].child_joints, std::vector<std::string>{"shoulder"});
  EXPECT_NEAR(m.totalMass(), 16.0, kTol);

  // base: mass, COM, inertia rotated from the inertial frame into the link frame
  const UrdfLink& base = m.link("base");
  ASSERT_TRUE(base.has_inertial);
  EXPECT_DOUBLE_EQ(base.mass, 12.5);
  EXPECT_NEAR((base.com.pos - Vec3(0, 0, 0.25)).norm(), 0.0, kTol);
  EXPECT_NEAR(base.com.rot.angularDistance(Quat(Eigen::AngleAxisd(M_PI / 2, Vec3::UnitZ()))), 0.0, 1e-9);
  Mat3 expected = Vec3(2.0, 1.0, 2.5).asDiagonal();
  EXPECT_NEAR((base.inertia - expected).norm(), 0.0, 1e-12) << base.inertia;
  ASSERT_EQ(base.visuals.size(), 1u);
  ASSERT_EQ(base.collisions.size(), 1u);
  const UrdfGeometry& box = base.collisions[0];
  EXPECT_EQ(box.name, "base_box");
  EXPECT_EQ(box.kind, UrdfGeometryKind::Box);
  EXPECT_NEAR((box.size - Vec3(1, 2, 0.5)).norm(), 0.0, kTol);
  EXPECT_NEAR((box.origin.pos - Vec3(0, 0, 0.25)).norm(), 0.0, kTol);

  // arm: cylinder collision, package:// mesh visual
  const UrdfLink& arm = m.link("arm");
  EXPECT_DOUBLE_EQ(arm.mass, 3.0);
  EXPECT_NEAR((arm.inertia - Mat3(Vec3(0.17, 0.17, 0.015).asDiagonal())).norm(), 0.0, kTol);
  ASSERT_EQ(arm.collisions.size(), 1u);
  EXPECT_EQ(arm.collisions[0].kind, UrdfGeometryKind::Cylinder);
  EXPECT_DOUBLE_EQ(arm.collisions[0].radius, 0.1);
  EXPECT_DOUBLE_EQ(arm.collisions[0].length, 0.8);
  ASSERT_EQ(arm.visuals.size(), 1u);
  const UrdfGeometry& vis = arm.visuals[0];
  EXPECT_EQ(vis.kind, UrdfGeometryKind::Mesh);
  EXPECT_EQ(vis.mesh_uri, "package://berm_sim/test/data/meshes/unit_cube.stl");
  EXPECT_TRUE(fs::path(vis.mesh_file).is_absolute());
  EXPECT_TRUE(fs::equivalent(vis.mesh_file, dataPath("meshes/unit_cube.stl"))) << vis.mesh_file;
  EXPECT_NEAR((vis.mesh_scale - Vec3(0.2, 0.2, 0.8)).norm(), 0.0, kTol);

  // tool: relative mesh path, off-diagonal inertia kept
  const UrdfLink& tool = m.link("tool");
  ASSERT_EQ(tool.collisions.size(), 1u);
  EXPECT_EQ(tool.collisions[0].kind, UrdfGeometryKind::Mesh);
  EXPECT_TRUE(fs::equivalent(tool.collisions[0].mesh_file, dataPath("meshes/unit_cube.stl")));
  EXPECT_EQ(tool.collisions[0].mesh_file,
            fs::path(dataPath("meshes/unit_cube.stl")).lexically_normal().string());
  EXPECT_DOUBLE_EQ(tool.inertia(0, 1), 0.001);
  EXPECT_DOUBLE_EQ(tool.inertia(1, 0), 0.001);
  EXPECT_DOUBLE_EQ(tool.inertia(1, 1), 0.003);

  // tool_tip: a massless frame with only a visual
  const UrdfLink& tip = m.link("tool_tip");
  EXPECT_FALSE(tip.has_inertial);
  EXPECT_EQ(tip.mass, 0.0);
  EXPECT_TRUE(tip.collisions.empty());
  ASSERT_EQ(tip.visuals.size(), 1u);
  EXPECT_EQ(tip.visuals[0].kind, UrdfGeometryKind::Sphere);
  EXPECT_DOUBLE_EQ(tip.visuals[0].radius, 0.02);
}

TEST_F(UrdfLoader, JointValues) {
  const RobotModel m = loadUrdf(dataPath("urdf/three_link.urdf"));
  const UrdfJoint& sh = m.joint("shoulder");
  EXPECT_EQ(sh.type, UrdfJointType::Revolute);
  EXPECT_STREQ(toString(sh.type), "revolute");
  EXPECT_EQ(sh.parent, "base");
  EXPECT_EQ(sh.child, "arm");
  EXPECT_NEAR((sh.origin.pos - Vec3(0, 0, 0.5)).norm(), 0.0, kTol);
  EXPECT_NEAR(sh.origin.rot.angularDistance(Quat(Eigen::AngleAxisd(0.5, Vec3::UnitZ()))), 0.0, 1e-9);
  EXPECT_NEAR((sh.axis - Vec3::UnitZ()).norm(), 0.0, kTol);
  EXPECT_TRUE(sh.has_limits);
  EXPECT_DOUBLE_EQ(sh.lower, -1.5);
  EXPECT_DOUBLE_EQ(sh.upper, 1.5);
  EXPECT_DOUBLE_EQ(sh.effort, 100.0);
  EXPECT_DOUBLE_EQ(sh.velocity, 2.0);
  EXPECT_DOUBLE_EQ(sh.damping, 0.5);
  EXPECT_DOUBLE_EQ(sh.friction, 0.1);

  const UrdfJoint& sl = m.joint("slide");
  EXPECT_EQ(sl.type, UrdfJointType::Prismatic);
  EXPECT_NEAR((sl.axis - Vec3::UnitY()).norm(), 0.0, kTol);  // "0 2 0" normalised
  EXPECT_DOUBLE_EQ(sl.lower, 0.0);
  EXPECT_DOUBLE_EQ(sl.upper, 0.3);
  EXPECT_NEAR((sl.origin.pos - Vec3(0, 0, 0.8)).norm(), 0.0, kTol);
  bool warned = false;
  for (const std::string& w : m.warnings) warned = warned || w.find("joint 'slide' <axis>") != std::string::npos;
  EXPECT_TRUE(warned);

  const UrdfJoint& tip = m.joint("tip");
  EXPECT_EQ(tip.type, UrdfJointType::Fixed);
  EXPECT_FALSE(tip.has_limits);
  EXPECT_EQ(tip.upper, std::numeric_limits<double>::infinity());
  EXPECT_EQ(tip.effort, std::numeric_limits<double>::infinity());

  EXPECT_EQ(m.findJoint("nope"), nullptr);
  EXPECT_EQ(m.findLink("nope"), nullptr);
  EXPECT_EQ(m.jointIndex("slide"), 1);
  EXPECT_EQ(m.linkIndex("tool_tip"), 3);
  EXPECT_THROW(m.link("nope"), std::out_of_range);
}

TEST_F(UrdfLoader, ContinuousPlanarFloatingJoints) {
  const std::string xml = robot(linkWith("a", kInertial) + linkWith("b", kInertial) +
                                linkWith("c", kInertial) + linkWith("d", kInertial) +
                                R"(<joint name="wheel" type="continuous"><parent link="a"/><child link="b"/>
                                     <axis xyz="0 1 0"/><limit effort="7" velocity="3"/></joint>
                                   <joint name="plane" type="planar"><parent link="a"/><child link="c"/>
                                     <axis xyz="0 0 1"/></joint>
                                   <joint name="free" type="floating"><parent link="a"/><child link="d"/></joint>)");
  const RobotModel m = loadUrdfString(xml, "inline.urdf");
  const UrdfJoint& w = m.joint("wheel");
  EXPECT_EQ(w.type, UrdfJointType::Continuous);
  EXPECT_FALSE(w.has_limits);
  EXPECT_EQ(w.lower, -std::numeric_limits<double>::infinity());
  EXPECT_DOUBLE_EQ(w.effort, 7.0);
  EXPECT_DOUBLE_EQ(w.velocity, 3.0);
  EXPECT_EQ(m.joint("plane").type, UrdfJointType::Planar);
  EXPECT_EQ(m.joint("free").type, UrdfJointType::Floating);
  // children of a link in document order
  EXPECT_EQ(m.link("a").child_joints, (std::vector<std::string>{"wheel", "plane", "free"}));
  EXPECT_EQ(m.links[1].name, "b");
  EXPECT_EQ(m.links[3].name, "d");
}

TEST_F(UrdfLoader, DefaultAxisIsX) {
  const std::string two = linkWith("a", kInertial) + linkWith("b", kInertial);
  const RobotModel m = loadUrdfString(
      robot(two + R"(<joint name="j1" type="continuous"><parent link="a"/><child link="b"/></joint>)"), "axis.urdf");
  EXPECT_EQ(m.joint("j1").axis, Vec3::UnitX());
  EXPECT_TRUE(m.warnings.empty());
  // <axis/> without xyz: urdfdom makes it 0 0 0, so it is refused with a hint
  EXPECT_TRUE(throwsAssetError(
      [&] {
        loadUrdfString(robot(two + R"(<joint name="j2" type="continuous"><parent link="a"/><child link="b"/><axis/></joint>)"),
                       "axis.urdf");
      },
      "axis.urdf", "joint 'j2' <axis>", "missing attribute 'xyz'"));
}

// ---------------------------------------------------------------- errors

TEST_F(UrdfLoader, MissingFile) {
  const std::string file = dataPath("urdf/does_not_exist.urdf");
  EXPECT_TRUE(throwsAssetError([&] { loadUrdf(file); }, file, "", "URDF file not found"));
  EXPECT_TRUE(throwsAssetError([&] { loadUrdf(dataPath("urdf")); }, dataPath("urdf"), "", "is a folder"));
}

// A FIFO as the URDF is refused before it is opened (#30:
// the loader opened it and waited for a writer; the YAML, berm and mesh
// readers already refused it). On the old code the open blocks until the
// thread below writes the FIFO's other end after 3 s.
TEST_F(UrdfLoader, NotARegularFileIsRefusedWithoutOpeningIt) {
  TempDir dir("urdf_fifo");
  const std::string fifo = (dir.path() / "robot.urdf").string();
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  std::thread unblock([&] {
    std::this_thread::sleep_for(std::chrono::seconds(3));
    const int fd = ::open(fifo.c_str(), O_WRONLY | O_NONBLOCK);
    if (fd >= 0) ::close(fd);
  });
  const auto t0 = std::chrono::steady_clock::now();
  EXPECT_TRUE(throwsAssetError([&] { loadUrdf(fifo); }, fifo, "", "is not a regular file"));
  EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(), 2.0);
  unblock.join();
}

TEST_F(UrdfLoader, MalformedXml) {
  const std::string file = dataPath("urdf/bad_malformed.urdf");
  EXPECT_TRUE(throwsAssetError([&] { loadUrdf(file); }, file, "XML line ", "malformed XML"));
  EXPECT_TRUE(throwsAssetError([&] { loadUrdfString("", "empty.urdf"); }, "empty.urdf", "XML", ""));
  EXPECT_TRUE(throwsAssetError([&] { loadUrdfString("<robt name='x'/>", "x.urdf"); }, "x.urdf", "<robt>",
                               "the root element must be <robot>"));
}

TEST_F(UrdfLoader, UnknownJointType) {
  const std::string file = dataPath("urdf/bad_joint_type.urdf");
  EXPECT_TRUE(throwsAssetError(
      [&] { loadUrdf(file); }, file, "joint 'bed_hinge'",
      "joint 'bed_hinge': unknown type 'slider' (expected fixed, revolute, continuous, prismatic, floating, planar)"));
}

TEST_F(UrdfLoader, NegativeMass) {
  const std::string file = dataPath("urdf/bad_negative_mass.urdf");
  EXPECT_TRUE(throwsAssetError([&] { loadUrdf(file); }, file, "link 'tyre_front_left' <inertial><mass>",
                               "link 'tyre_front_left' <inertial><mass>: mass must be positive, got -5300"));
  const std::string zero = robot(linkWith(
      "z", "<inertial><mass value=\"0\"/><inertia ixx=\"1\" ixy=\"0\" ixz=\"0\" iyy=\"1\" iyz=\"0\" izz=\"1\"/></inertial>"));
  EXPECT_TRUE(throwsAssetError([&] { loadUrdfString(zero, "z.urdf"); }, "z.urdf", "link 'z' <inertial><mass>",
                               "mass must be positive, got 0"));
  const std::string nan = robot(linkWith(
      "n", "<inertial><mass value=\"nan\"/><inertia ixx=\"1\" ixy=\"0\" ixz=\"0\" iyy=\"1\" iyz=\"0\" izz=\"1\"/></inertial>"));
  EXPECT_TRUE(throwsAssetError([&] { loadUrdfString(nan, "n.urdf"); }, "n.urdf", "link 'n' <inertial><mass>",
                               "is not a finite number"));
}

TEST_F(UrdfLoader, NonPositiveDefiniteInertia) {
  const std::string file = dataPath("urdf/bad_inertia.urdf");
  EXPECT_TRUE(throwsAssetError([&] { loadUrdf(file); }, file, "link 'chassis' <inertial><inertia>",
                               "inertia is not positive definite"));
}

TEST_F(UrdfLoader, InertiaTriangleInequality) {
  const std::string xml = robot(linkWith(
      "rod", "<inertial><mass value=\"1\"/><inertia ixx=\"1\" ixy=\"0\" ixz=\"0\" iyy=\"1\" iyz=\"0\" izz=\"3\"/></inertial>"));
  EXPECT_TRUE(throwsAssetError([&] { loadUrdfString(xml, "rod.urdf"); }, "rod.urdf", "link 'rod' <inertial><inertia>",
                               "violate the triangle inequality"));
}

TEST_F(UrdfLoader, MissingMeshFile) {
  const std::string file = dataPath("urdf/bad_missing_mesh.urdf");
  EXPECT_TRUE(throwsAssetError([&] { loadUrdf(file); }, file,
                               "link 'dump_body' <collision><geometry><mesh>",
                               "mesh file not found: '" +
                                   fs::path(dataPath("meshes/no_such_mesh.stl")).lexically_normal().string() +
                                   "' (from 'package://berm_sim/test/data/meshes/no_such_mesh.stl')"));
}

TEST_F(UrdfLoader, UnresolvablePackageUri) {
  const std::string file = dataPath("urdf/bad_package.urdf");
  EXPECT_TRUE(throwsAssetError([&] { loadUrdf(file); }, file, "link 'cab' <visual><geometry><mesh>",
                               "cannot resolve 'package://no_such_package_berm_sim_test/meshes/cab.stl'"));
}

TEST_F(UrdfLoader, ZeroLengthAxis) {
  const std::string xml = robot(linkWith("a", kInertial) + linkWith("b", kInertial) +
                                R"(<joint name="hinge" type="revolute"><parent link="a"/><child link="b"/>
                                   <axis xyz="0 0 0"/><limit lower="0" upper="1" effort="1" velocity="1"/></joint>)");
  EXPECT_TRUE(throwsAssetError([&] { loadUrdfString(xml, "axis.urdf"); }, "axis.urdf", "joint 'hinge' <axis>",
                               "axis must have a non-zero length"));
}

TEST_F(UrdfLoader, CollisionNeedsInertial) {
  const std::string xml = robot(linkWith("ghost", "<collision><geometry><sphere radius=\"1\"/></geometry></collision>"));
  EXPECT_TRUE(throwsAssetError([&] { loadUrdfString(xml, "ghost.urdf"); }, "ghost.urdf", "link 'ghost'",
                               "has a <collision> but no <inertial>"));
}

TEST_F(UrdfLoader, BadGeometry) {
  auto withCollision = [](const std::string& geom) {
    return robot(linkWith("a", std::string(kInertial) + "<collision><geometry>" + geom + "</geometry></collision>" +
                                   "<collision name=\"second\"><geometry><sphere radius=\"1\"/></geometry></collision>"));
  };
  // urdfdom would log these and silently drop the collision; we stop
  EXPECT_TRUE(throwsAssetError([&] { loadUrdfString(withCollision("<box size=\"1 2\"/>"), "g.urdf"); }, "g.urdf",
                               "link 'a' <collision>[1]<geometry><box>", "is not three finite numbers"));
  EXPECT_TRUE(throwsAssetError([&] { loadUrdfString(withCollision("<cylinder radius=\"1\"/>"), "g.urdf"); }, "g.urdf",
                               "link 'a' <collision>[1]<geometry><cylinder>", "missing attribute 'length'"));
  EXPECT_TRUE(throwsAssetError([&] { loadUrdfString(withCollision("<torus/>"), "g.urdf"); }, "g.urdf",
                               "<geometry><torus>", "unknown geometry <torus>"));
  EXPECT_TRUE(throwsAssetError([&] { loadUrdfString(withCollision("<box size=\"1 -2 1\"/>"), "g.urdf"); }, "g.urdf",
                               "link 'a' <collision>[1]<geometry><box>", "size must be positive"));
  EXPECT_TRUE(throwsAssetError([&] { loadUrdfString(withCollision("<sphere radius=\"0\"/>"), "g.urdf"); }, "g.urdf",
                               "link 'a' <collision>[1]<geometry><sphere>", "radius must be positive, got 0"));
  const std::string mesh =
      "<mesh filename=\"package://berm_sim/test/data/meshes/unit_cube.stl\" scale=\"1 0 1\"/>";
  EXPECT_TRUE(throwsAssetError([&] { loadUrdfString(withCollision(mesh), "g.urdf"); }, "g.urdf",
                               "link 'a' <collision>[1]<geometry><mesh>", "scale must be positive, got '1 0 1'"));
  EXPECT_TRUE(throwsAssetError([&] { loadUrdfString(withCollision(""), "g.urdf"); }, "g.urdf",
                               "link 'a' <collision>[1]<geometry>", "empty <geometry>"));
}

TEST_F(UrdfLoader, BadStructure) {
  const std::string two = linkWith("a", kInertial) + linkWith("b", kInertial);
  EXPECT_TRUE(throwsAssetError(
      [&] {
        loadUrdfString(robot(two + R"(<joint name="j" type="fixed"><parent link="a"/><child link="c"/></joint>)"),
                       "s.urdf");
      },
      "s.urdf", "joint 'j' <child>", "link 'c' is not defined"));
  EXPECT_TRUE(throwsAssetError([&] { loadUrdfString(robot(two + linkWith("a", "")), "s.urdf"); }, "s.urdf", "link 'a'",
                               "defined twice (first at line 3)"));
  EXPECT_TRUE(throwsAssetError(
      [&] {
        loadUrdfString(robot(two + R"(<joint name="j" type="revolute"><parent link="a"/><child link="b"/></joint>)"),
                       "s.urdf");
      },
      "s.urdf", "joint 'j'", "a revolute joint needs a <limit>"));
  EXPECT_TRUE(throwsAssetError(
      [&] {
        loadUrdfString(robot(two + R"(<joint name="j" type="prismatic"><parent link="a"/><child link="b"/>
                                       <limit lower="1" upper="0" effort="1" velocity="1"/></joint>)"),
                       "s.urdf");
      },
      "s.urdf", "joint 'j' <limit>", "lower 1 is above upper 0"));
  // two roots: only urdfdom notices; its logged error becomes the message
  EXPECT_TRUE(throwsAssetError([&] { loadUrdfString(robot(two), "s.urdf"); }, "s.urdf", "",
                               "urdfdom rejected the file: Failed to find root link: Two root links found"));
}

TEST_F(UrdfLoader, UrdfdomErrorsTheXmlCheckDoesNotCover) {
  // A bad material colour: urdfdom logs an error, drops the material and
  // still returns a model; the logged error must make the load fail.
  const std::string xml = robot(linkWith(
      "a", std::string(kInertial) +
               "<visual><geometry><sphere radius=\"1\"/></geometry><material name=\"m\"><color rgba=\"1 0 x 1\"/></material></visual>"));
  EXPECT_TRUE(throwsAssetError([&] { loadUrdfString(xml, "c.urdf"); }, "c.urdf", "<robot>",
                               "urdfdom rejected the file: Material [m] has malformed color rgba values"));
}

// Joints that close a loop are refused before urdfdom sees them, naming the
// loop (#30: urdfdom said "No root link found" and leaked the loop's links,
// shared pointers pointing at each other: LeakSanitizer in the sanitizer job).
TEST_F(UrdfLoader, AJointLoopIsRefusedNamingIt) {
  const std::string cycle = robot(linkWith("a", kInertial) + linkWith("b", kInertial) +
                                  R"(<joint name="j" type="fixed"><parent link="a"/><child link="b"/></joint>
                                     <joint name="k" type="fixed"><parent link="b"/><child link="a"/></joint>)");
  EXPECT_TRUE(throwsAssetError([&] { loadUrdfString(cycle, "cycle.urdf"); }, "cycle.urdf", "joint 'j'",
                               "the joints form a loop (each link, then its parent): 'a' -> 'b' -> 'a'"));
  // A loop beside a proper tree (root r): urdfdom would report two roots.
  const std::string beside = robot(linkWith("r", kInertial) + linkWith("a", kInertial) + linkWith("b", kInertial) +
                                   linkWith("c", kInertial) +
                                   R"(<joint name="ra" type="fixed"><parent link="r"/><child link="a"/></joint>
                                      <joint name="bc" type="fixed"><parent link="b"/><child link="c"/></joint>
                                      <joint name="cb" type="fixed"><parent link="c"/><child link="b"/></joint>)");
  EXPECT_TRUE(throwsAssetError([&] { loadUrdfString(beside, "beside.urdf"); }, "beside.urdf", "joint '",
                               "the joints form a loop (each link, then its parent): 'b' -> 'c' -> 'b'"));
}
