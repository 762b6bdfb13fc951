// `berm_sim render-bag BAG --out DIR`: re-renders a run recorded by
// berm_sim_node (record:=true) from its bag, without simulating. See
// README.md, "Rendering". Built only with catkin (rosbag).
#include <rosbag/bag.h>
#include <rosbag/view.h>
#include <sensor_msgs/PointCloud2.h>
#include <tf2_msgs/TFMessage.h>
#include <visualization_msgs/MarkerArray.h>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <map>
#include <string>

#include "berm_sim/assets/asset_error.h"
#include "berm_sim/assets/json_line.h"
#include "berm_sim/assets/output_files.h"
#include "berm_sim/assets/robot_model.h"
#include "berm_sim/render/run_frames.h"
#include "berm_sim/study/package_files.h"
#include "cli.h"
#include "commands.h"

namespace berm_sim {

namespace {

const char* kUsage =
    "usage: berm_sim render-bag BAG --out DIR [options]\n"
    "\n"
    "Renders a bag recorded by berm_sim_node (record:=true) without simulating:\n"
    "DIR/frame_NNNNN.png every 1/fps of the bag's time, from its first to its last\n"
    "/tf message, and DIR/run.mp4 when ffmpeg is installed. The truck comes from the\n"
    "bag's /tf and the package's URDF, the rock from the latest ~particles cloud\n"
    "(record_particle_decimation:=1 gives every cloud), the berm lines from ~berm.\n"
    "\n"
    "Options:\n"
    "  --out DIR          the frame folder (required)\n"
    "  --camera C         side, oblique, top, behind, follow (default oblique)\n"
    "  --fps F            frames per second of bag time (default 25)\n"
    "  --size WxH         frame size (default 1280x720)\n"
    "  --colour-by C      speed (0-3 m/s) or radius\n"
    "  --node NAME        the recording node's name (default /berm_sim_node)\n"
    "  --file FILE        a YAML map of these options (the command line overrides it)\n"
    "  -h, --help         this text\n"
    "Exit status: 0 done, 2 bad usage, 3 a bag that cannot be read.\n";

[[noreturn]] void usageError(const std::string& m) { cli::usageError(m, kUsage); }

Pose poseOf(const geometry_msgs::Transform& t) {
  Pose p;
  p.pos = Vec3(t.translation.x, t.translation.y, t.translation.z);
  p.rot = Quat(t.rotation.w, t.rotation.x, t.rotation.y, t.rotation.z).normalized();
  return p;
}

struct TfTree {
  std::map<std::string, std::pair<std::string, Pose>> parent;  // child -> (parent, pose in parent)
  void add(const tf2_msgs::TFMessage& m) {
    for (const auto& t : m.transforms) parent[t.child_frame_id] = {t.header.frame_id, poseOf(t.transform)};
  }
  bool world(const std::string& frame, Pose& out) const {
    Pose p;
    std::string f = frame;
    for (int depth = 0; depth < 64; ++depth) {
      // odom is world (identity) in the node's frames, also when a bag lacks /tf_static.
      if (f == "world" || (f == "odom" && !parent.count("odom"))) {
        out = p;
        return true;
      }
      const auto it = parent.find(f);
      if (it == parent.end() && f == "chassis") {  // base_link -> chassis is the identity
        f = "base_link";
        continue;
      }
      if (it == parent.end()) return false;
      p = it->second.second * p;
      f = it->second.first;
    }
    return false;
  }
};

struct BagOptions {
  std::string bag_file, out, node = "/berm_sim_node";
  RunRenderOptions ro;
};

/// Sets one option from its name (without dashes) and text.
void setBagOption(BagOptions& o, const std::string& name, const std::string& v) {
  const std::string n = cli::optionName(name);
  const std::string a = "--" + n;
  if (n == "out") o.out = v;
  else if (n == "camera") o.ro.camera = v;
  else if (n == "fps") o.ro.fps = cli::parseNumber(a, v, kUsage);
  else if (n == "colour-by" || n == "color-by") o.ro.colour_by = v;
  else if (n == "node") o.node = v;
  else if (n == "size") {
    if (std::sscanf(v.c_str(), "%dx%d", &o.ro.width, &o.ro.height) != 2) usageError("--size must be WIDTHxHEIGHT");
  } else usageError("unknown option '" + a + "'");
}

/// The command line (cli::parseOptions: BAG, then options or --file); false
/// for --help (printed). Bad usage exits with 2.
bool parseBagOptions(int argc, char** argv, BagOptions& o) {
  return cli::parseOptions(
      argc, argv, kUsage, {}, [&](const std::string& n, const std::string& v) { setBagOption(o, n, v); },
      [&](const std::string& a) {
        if (!o.bag_file.empty()) usageError("unexpected argument '" + a + "'");
        o.bag_file = a;
      });
}

/// What must hold before the bag is opened: a bag, a writable --out and
/// render options a bag can give (no displacement: the bag has no start).
void checkBagOptions(const BagOptions& o) {
  if (o.bag_file.empty()) usageError("no bag given");
  if (o.out.empty()) usageError("--out DIR is required");
  if (o.ro.colour_by == "displacement") usageError("--colour-by: speed or radius for a bag");
  try {
    validate(o.ro);
  } catch (const std::invalid_argument& e) {
    usageError(e.what());
  }
  if (!fileExists(o.bag_file)) usageError("no such bag '" + o.bag_file + "'");
  cli::requireWritableFolder("--out", o.out, kUsage);
}

/// A bag replayed message by message: the latest /tf, particle cloud and
/// berm lines make up the scene, and a frame is rendered every 1/fps of bag
/// time from the first /tf that places the truck to the last /tf.
class BagReplay {
 public:
  BagReplay(const BagOptions& o, const std::vector<LinkVisual>& visuals)
      : o_(o), visuals_(visuals), renderer_(o.ro.width, o.ro.height, o.ro.samples),
        font_(std::max(10, o.ro.height / 36)) {}

  /// Reads the whole bag, rendering the frames as they fall due.
  void replay(rosbag::Bag& bag) {
    rosbag::View view(bag);
    for (const rosbag::MessageInstance& m : view) {
      const double t = m.getTime().toSec();
      const std::string& topic = m.getTopic();
      // Frames due before this message show the state so far.
      while (have_tf_ && t0_ >= 0.0 && t > next_ + 1e-9) renderNext();
      if (topic == "/tf" || topic == "/tf_static") {
        if (auto tm = m.instantiate<tf2_msgs::TFMessage>()) onTf(*tm, topic, t);
      } else if (topic == o_.node + "/particles") {
        if (auto pc = m.instantiate<sensor_msgs::PointCloud2>()) onParticles(*pc);
      } else if (topic == o_.node + "/berm") {
        if (auto ma = m.instantiate<visualization_msgs::MarkerArray>()) onBerm(*ma);
      }
    }
    while (have_tf_ && next_ <= last_tf_ + 1e-9) renderNext();
  }

  int frames() const { return frames_; }
  /// Bag time from the first to the last truck frame [s].
  double seconds() const { return last_tf_ - t0_; }

 private:
  void renderNext() {
    render(next_);
    next_ = t0_ + frames_ / o_.ro.fps;
  }

  void onTf(const tf2_msgs::TFMessage& tm, const std::string& topic, double t) {
    tf_.add(tm);
    Pose probe;
    if (topic == "/tf" && tf_.world("base_link", probe)) {
      // Frames start once the truck's frame resolves (after /tf_static).
      have_tf_ = true;
      last_tf_ = t;
      if (t0_ < 0.0) t0_ = next_ = t;
    }
  }

  /// The rock: the cloud's x, y, z, radius (and speed, if there), coloured
  /// by speed or radius. A cloud without the four fields is ignored.
  void onParticles(const sensor_msgs::PointCloud2& pc) {
    spheres_.clear();
    r_max_ = 0.0;
    int off[5] = {-1, -1, -1, -1, -1};
    const char* names[5] = {"x", "y", "z", "radius", "speed"};
    for (const auto& f : pc.fields)
      for (int k = 0; k < 5; ++k)
        if (f.name == names[k] && f.datatype == sensor_msgs::PointField::FLOAT32) off[k] = static_cast<int>(f.offset);
    if (off[0] < 0 || off[1] < 0 || off[2] < 0 || off[3] < 0) return;
    for (std::size_t i = 0; i < static_cast<std::size_t>(pc.width) * pc.height; ++i) {
      float v[5] = {0, 0, 0, 0, 0};
      for (int k = 0; k < 5; ++k)
        if (off[k] >= 0) std::memcpy(&v[k], &pc.data[i * pc.point_step + off[k]], 4);
      r_max_ = std::max(r_max_, static_cast<double>(v[3]));
      spheres_.push_back({Vec3(v[0], v[1], v[2]), v[3], Vec3::Zero()});
      spheres_.back().colour = Vec3(v[4], 0, 0);  // the value, coloured below
    }
    const double top = colourTop(o_.ro, r_max_);
    for (SphereInstance& s : spheres_)
      s.colour = colourRamp((o_.ro.colour_by == "speed" ? s.colour.x() : s.radius) / top);
  }

  /// The berm's criteria lines: each marker's points in pairs.
  void onBerm(const visualization_msgs::MarkerArray& ma) {
    base_.lines.clear();
    for (const auto& mk : ma.markers)
      for (std::size_t i = 0; i + 1 < mk.points.size(); i += 2)
        base_.lines.push_back({Vec3(mk.points[i].x, mk.points[i].y, mk.points[i].z),
                               Vec3(mk.points[i + 1].x, mk.points[i + 1].y, mk.points[i + 1].z),
                               Vec3(mk.color.r, mk.color.g, mk.color.b)});
  }

  /// One frame at bag time t: the scene, a caption and the colour bar.
  void render(double t) {
    RenderScene s = base_;
    s.spheres = spheres_;
    Pose chassis;
    tf_.world("base_link", chassis);  // resolves: frames start only once it does
    for (const LinkVisual& v : visuals_) {
      Pose lp;
      if (tf_.world(v.link, lp)) s.meshes.push_back({v.mesh, lp * v.origin, v.colour});
    }
    const Vec3 vel = t > last_t_ ? Vec3((chassis.pos - last_chassis_) / (t - last_t_)) : Vec3::Zero();
    s.terrain_centre = Vec3(std::round(0.5 * chassis.pos.x()), std::round(chassis.pos.y()), 0.0);
    Image img = renderer_.render(s, presetCamera(o_.ro.camera, chassis.pos, vel, o_.ro.width, o_.ro.height));
    annotate(img, t);
    char name[64];
    std::snprintf(name, sizeof name, "/frame_%05d.png", frames_++);
    writePng(o_.out + name, img);
    last_chassis_ = chassis.pos;
    last_t_ = t;
  }

  void annotate(Image& img, double t) const {
    char line[200];
    std::snprintf(line, sizeof line, "replay of %s  |  bag time %.2f s",
                  o_.bag_file.substr(o_.bag_file.rfind('/') + 1).c_str(), t - t0_);
    const int px = font_.pixelHeight();
    fillRect(img, px / 2, px / 2, font_.width(line) + px, 2 * px, Vec3(0, 0, 0), 0.45);
    font_.draw(img, px, px / 2 + px + px / 4, line, Vec3(1, 1, 1));
    char hi[32];
    std::snprintf(hi, sizeof hi, "%.2g", colourTop(o_.ro, r_max_));
    drawColourBar(img, font_, img.width - 5 * px, img.height - img.height / 3 - 2 * px, px, img.height / 3,
                  o_.ro.colour_by == "speed" ? "speed (m/s)" : "radius (m)", "0", hi);
  }

  const BagOptions& o_;
  const std::vector<LinkVisual>& visuals_;
  Renderer renderer_;
  TextOverlay font_;

  TfTree tf_;
  RenderScene base_;  // terrain + berm lines
  std::vector<SphereInstance> spheres_;
  double r_max_ = 0.0;
  bool have_tf_ = false;
  double t0_ = -1.0, next_ = 0.0, last_tf_ = -1.0;
  int frames_ = 0;
  Vec3 last_chassis_ = Vec3::Zero();
  double last_t_ = 0.0;
};

}  // namespace

int renderBagCommand(int argc, char** argv) {
  BagOptions o;
  if (!parseBagOptions(argc, argv, o)) return 0;
  checkBagOptions(o);

  rosbag::Bag bag;
  try {
    bag.open(o.bag_file, rosbag::bagmode::Read);
  } catch (const std::exception& e) {
    throw AssetError(o.bag_file, "", std::string("not a readable bag: ") + e.what());
  }
  const RobotModel model = loadUrdf(packageFile("urdf/cat797f.urdf", "the truck URDF"));
  const std::vector<LinkVisual> visuals = loadLinkVisuals(model);
  makeDirectories(o.out);
  BagReplay replay(o, visuals);
  replay.replay(bag);
  bag.close();
  if (replay.frames() == 0)
    throw AssetError(o.bag_file, "/tf", "the bag holds no truck frames (was it recorded by berm_sim_node?)");
  const std::string video = assembleVideo(o.out, o.ro.fps);
  const Json j{{"bag", o.bag_file}, {"frames", replay.frames()}, {"fps", jsonSig(o.ro.fps)},
               {"bag_seconds", jsonFixed(replay.seconds(), 3)}, {"out", o.out}, {"video", video}};
  std::printf("%s\n", jsonLine(j).c_str());
  return 0;
}

}  // namespace berm_sim
