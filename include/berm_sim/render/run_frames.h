// Pictures of a scenario run: the scene of a ScenarioRun (particles coloured
// by speed, radius or displacement; the truck from its URDF visuals; the
// C1/C2 lines and the berm outline), camera presets matching the study's
// views, and a recorder that writes numbered frames, three key frames and an
// MP4 (Debian's ffmpeg, when installed).
#pragma once

#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "berm_sim/render/overlay.h"
#include "berm_sim/render/renderer.h"
#include "berm_sim/study/scenario.h"

namespace berm_sim {

struct RunRenderOptions {
  std::string colour_by = "speed";  // speed, radius, displacement
  double colour_max = 0.0;          // top of the colour ramp; 0: 3 m/s, the largest radius, 0.5 m
  std::string camera = "oblique";   // side, oblique, top, behind, follow, free
  Vec3 eye = Vec3(-30, -20, 12), target = Vec3(0, 15, 1);  // the free camera (world)
  double fov_deg = 40.0;            // vertical field of view (every camera)
  int width = 1280, height = 720, samples = 4;
  double fps = 25.0;                // frames per simulated second
  bool video = true;                // assemble frames into run.mp4 when ffmpeg exists
  bool overlay = true;              // text (scenario, time, speed) and the colour bar
};

/// Throws std::invalid_argument naming a bad option.
void validate(const RunRenderOptions& o);

/// The names camera presets accept.
const std::vector<std::string>& cameraPresets();

/// A visual of a URDF link: its mesh (loaded, or a tessellated box,
/// cylinder or sphere), its pose in the link frame and its colour.
struct LinkVisual {
  std::string link;
  std::shared_ptr<const TriMesh> mesh;
  Pose origin;
  Vec3 colour;
};
/// Every <visual> of every link of `model`. Throws AssetError for a mesh
/// that does not load.
std::vector<LinkVisual> loadLinkVisuals(const RobotModel& model);

/// A preset camera ("side", "oblique", "top", "behind", "follow") for a truck
/// whose chassis is at `chassis` moving at `velocity` (berm frame). Throws
/// std::invalid_argument for another name.
Camera presetCamera(const std::string& preset, const Vec3& chassis, const Vec3& velocity, int width, int height);

/// The particle colour of RunRenderOptions::colour_by: the value's share of
/// the ramp's top (colour_max or its default; r_max for radius).
double colourTop(const RunRenderOptions& o, double r_max);

/// The berm outline and criteria lines of a geometry.
void addBermLines(RenderScene& s, const BermGeometry& g, const CriteriaLines& lines);

/// Assembles <dir>/frame_%05d.png into <dir>/run.mp4 (H.264) with Debian's
/// ffmpeg when it is installed; returns the video's path or why there is
/// none (the frames are kept either way).
std::string assembleVideo(const std::string& dir, double fps);

/// The scene builder of one run: loads the truck's visual meshes once.
class RunScene {
 public:
  explicit RunScene(const ScenarioRun& run);
  RenderScene build(const ScenarioRun& run, const RunRenderOptions& o) const;
  /// A preset camera ("side", "oblique", "top", "behind", "follow") for the
  /// run's current state. Throws std::invalid_argument for another name.
  Camera camera(const ScenarioRun& run, const std::string& preset, int width, int height) const;

 private:
  struct Visual {
    std::size_t link;
    std::shared_ptr<const TriMesh> mesh;
    Pose origin;  // mesh frame in the link frame
    Vec3 colour;
  };
  std::vector<Visual> visuals_;
  std::vector<Vec3> start_;  // particle positions at the start (displacement)
};

/// Renders a run as it is stepped: call frame() after every step.
class FrameRecorder {
 public:
  /// Creates `dir`. Throws std::invalid_argument, RenderError, AssetError.
  FrameRecorder(const std::string& dir, const ScenarioRun& run, const RunRenderOptions& o);
  ~FrameRecorder();
  /// Renders a frame when one is due (every 1 / fps of simulated time).
  void frame(const ScenarioRun& run);
  /// The final frame, the key frames and the video. Returns a line saying
  /// what was written.
  std::string finish(const ScenarioRun& run);
  int frames() const { return frames_; }
  /// Called with every frame rendered (the ROS node publishes it).
  std::function<void(const Image&, const Camera&)> on_frame;
  double renderSeconds() const { return render_s_; }

 private:
  Image renderNow(const ScenarioRun& run);
  void drawOverlay(Image& img, const ScenarioRun& run) const;
  std::string dir_;
  RunRenderOptions o_;
  RunScene scene_;
  Renderer renderer_;
  std::unique_ptr<TextOverlay> font_;
  double next_t_ = 0.0, render_s_ = 0.0;
  int frames_ = 0;
  Image last_before_contact_, max_climb_;
  bool contact_seen_ = false;
  double max_climb_m_ = -1.0;
  std::vector<double> first_z_;
};

}  // namespace berm_sim
