#include "berm_sim/render/run_frames.h"

#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <stdexcept>
#include <vector>

#include "berm_sim/assets/mesh_loader.h"
#include "berm_sim/assets/output_files.h"
#include "berm_sim/core/world.h"
#include "berm_sim/study/truck.h"

extern char** environ;  // unistd.h declares it only with _GNU_SOURCE

namespace berm_sim {

namespace {

std::shared_ptr<const TriMesh> boxMesh(const Vec3& size) {
  std::vector<double> v;
  for (int i = 0; i < 8; ++i) {
    v.push_back((i & 1 ? 0.5 : -0.5) * size.x());
    v.push_back((i & 2 ? 0.5 : -0.5) * size.y());
    v.push_back((i & 4 ? 0.5 : -0.5) * size.z());
  }
  return std::make_shared<const TriMesh>(v, std::vector<std::uint32_t>{0, 2, 1, 1, 2, 3, 4, 5, 6, 5, 7, 6,
                                                                       0, 1, 4, 1, 5, 4, 2, 6, 3, 3, 6, 7,
                                                                       0, 4, 2, 2, 4, 6, 1, 3, 5, 3, 7, 5});
}

/// A closed cylinder along the local z axis, centred on the origin.
std::shared_ptr<const TriMesh> cylinderMesh(double r, double len, int n = 32) {
  std::vector<double> v;
  std::vector<std::uint32_t> f;
  for (int k = 0; k < n; ++k) {
    const double a = 2.0 * M_PI * k / n;
    for (double z : {-0.5 * len, 0.5 * len}) {
      v.push_back(r * std::cos(a));
      v.push_back(r * std::sin(a));
      v.push_back(z);
    }
  }
  const std::uint32_t c0 = static_cast<std::uint32_t>(v.size() / 3);
  v.insert(v.end(), {0, 0, -0.5 * len, 0, 0, 0.5 * len});
  for (int k = 0; k < n; ++k) {
    const std::uint32_t a = 2 * k, b = 2 * ((k + 1) % n);
    f.insert(f.end(), {a, b, a + 1, a + 1, b, b + 1, c0, b, a, c0 + 1, a + 1, b + 1});
  }
  return std::make_shared<const TriMesh>(v, f);
}

/// A UV sphere.
std::shared_ptr<const TriMesh> sphereMesh(double r, int n = 16) {
  std::vector<double> v;
  std::vector<std::uint32_t> f;
  const int rings = n / 2;
  for (int i = 0; i <= rings; ++i) {
    const double t = M_PI * i / rings;
    for (int k = 0; k < n; ++k) {
      const double a = 2.0 * M_PI * k / n;
      v.insert(v.end(), {r * std::sin(t) * std::cos(a), r * std::sin(t) * std::sin(a), r * std::cos(t)});
    }
  }
  for (int i = 0; i < rings; ++i)
    for (int k = 0; k < n; ++k) {
      const std::uint32_t a = i * n + k, b = i * n + (k + 1) % n, c = a + n, d = b + n;
      if (i > 0) f.insert(f.end(), {a, c, b});
      if (i < rings - 1) f.insert(f.end(), {b, c, d});
    }
  return std::make_shared<const TriMesh>(v, f);
}

Vec3 linkColour(const std::string& link) {
  if (link.find("tyre") != std::string::npos) return Vec3(0.13, 0.13, 0.13);
  if (link.find("chassis") != std::string::npos || link.find("dump") != std::string::npos)
    return Vec3(0.95, 0.72, 0.08);
  return Vec3(0.45, 0.45, 0.45);
}

}  // namespace

void validate(const RunRenderOptions& o) {
  if (o.colour_by != "speed" && o.colour_by != "radius" && o.colour_by != "displacement")
    throw std::invalid_argument("render: colour by speed, radius or displacement, got '" + o.colour_by + "'");
  if (std::find(cameraPresets().begin(), cameraPresets().end(), o.camera) == cameraPresets().end())
    throw std::invalid_argument("render: camera must be side, oblique, top, behind, follow or free, got '" + o.camera + "'");
  if (!(o.fov_deg >= 5.0 && o.fov_deg <= 150.0)) throw std::invalid_argument("render: the field of view must be 5-150 deg");
  if (!o.eye.allFinite() || !o.target.allFinite() || (o.eye - o.target).norm() < 1e-3)
    throw std::invalid_argument("render: the free camera needs finite, distinct eye and target");
  if (o.width < 16 || o.height < 16 || o.width > 8192 || o.height > 8192)
    throw std::invalid_argument("render: width and height must be 16-8192 pixels");
  if (o.samples < 1 || o.samples > 16) throw std::invalid_argument("render: samples must be 1-16");
  if (!(o.fps > 0.0 && o.fps <= 1000.0)) throw std::invalid_argument("render: fps must be in (0, 1000]");
  if (!(o.colour_max >= 0.0) || !std::isfinite(o.colour_max)) throw std::invalid_argument("render: colour max must be >= 0");
}

const std::vector<std::string>& cameraPresets() {
  static const std::vector<std::string> p{"side", "oblique", "top", "behind", "follow", "free"};
  return p;
}

std::vector<LinkVisual> loadLinkVisuals(const RobotModel& m) {
  std::vector<LinkVisual> out;
  for (const UrdfLink& l : m.links) {
    for (const UrdfGeometry& g : l.visuals) {
      LinkVisual v;
      v.link = l.name;
      v.origin = g.origin;
      v.colour = linkColour(l.name);
      switch (g.kind) {
        case UrdfGeometryKind::Mesh:
          v.mesh = std::make_shared<const TriMesh>(loadTriMesh(g.mesh_file, g.mesh_scale));
          break;
        case UrdfGeometryKind::Box: v.mesh = boxMesh(g.size); break;
        case UrdfGeometryKind::Cylinder: v.mesh = cylinderMesh(g.radius, g.length); break;
        case UrdfGeometryKind::Sphere: v.mesh = sphereMesh(g.radius); break;
      }
      if (v.mesh) out.push_back(v);
    }
  }
  return out;
}

double colourTop(const RunRenderOptions& o, double r_max) {
  if (o.colour_max > 0.0) return o.colour_max;
  if (o.colour_by == "speed") return 3.0;
  if (o.colour_by == "radius") return std::max(r_max, 1e-6);
  return 0.5;
}

void addBermLines(RenderScene& s, const BermGeometry& g, const CriteriaLines& cl) {
  const double w2 = 0.5 * g.baseWidth(), b2 = 0.5 * g.top_width, h = g.height;
  const Vec3 prof[4] = {Vec3(-w2, 0, 0.01), Vec3(-b2, 0, h), Vec3(b2, 0, h), Vec3(w2, 0, 0.01)};
  const Vec3 outline(0.35, 0.3, 0.25);
  for (double y : {0.0, g.length})
    for (int k = 0; k < 3; ++k) s.lines.push_back({prof[k] + Vec3(0, y, 0), prof[k + 1] + Vec3(0, y, 0), outline});
  s.lines.push_back({Vec3(cl.c1_x, 0, h + 0.05), Vec3(cl.c1_x, g.length, h + 0.05), Vec3(0.1, 0.9, 0.1)});
  if (cl.c2_applies) s.lines.push_back({Vec3(cl.c2_x, 0, 0.03), Vec3(cl.c2_x, g.length, 0.03), Vec3(0.9, 0.1, 0.1)});
}

Camera presetCamera(const std::string& preset, const Vec3& c, const Vec3& v, int width, int height) {
  const Vec3 focus(0.5 * (std::min(c.x(), 0.0) - 2.0), c.y(), 1.5);  // between the truck and the berm
  Camera cam;
  cam.width = width;
  cam.height = height;
  cam.fov_y_deg = 40.0;
  if (preset == "side") {
    cam.eye = focus + Vec3(0, -45, 4);
    cam.target = focus;
  } else if (preset == "oblique") {
    cam.eye = focus + Vec3(-26, -34, 18);
    cam.target = focus;
  } else if (preset == "top") {
    cam.eye = focus + Vec3(0, 0, 65);
    cam.target = focus;
    cam.up = Vec3::UnitY();
  } else if (preset == "behind" || preset == "follow") {
    Vec3 dir = Vec3(v.x(), v.y(), 0.0);
    if (dir.norm() < 0.3) dir = Vec3(1, 0, 0);  // toward the berm
    dir.normalize();
    if (preset == "behind") {
      cam.eye = c - 26.0 * dir + Vec3(0, 0, 9);
      cam.target = c + 8.0 * dir;
    } else {
      cam.eye = c + Vec3(-14, -18, 9);
      cam.target = c;
    }
  } else {
    throw std::invalid_argument("render: unknown camera '" + preset + "'");
  }
  return cam;
}

namespace {

/// Runs `args` (args[0] found on PATH) without a shell, so that no path needs
/// quoting; its exit status, or -1 if it could not be started (not installed).
int runProgram(const std::vector<std::string>& args) {
  std::vector<char*> argv;
  for (const std::string& a : args) argv.push_back(const_cast<char*>(a.c_str()));
  argv.push_back(nullptr);
  pid_t pid = 0;
  if (::posix_spawnp(&pid, argv[0], nullptr, nullptr, argv.data(), environ) != 0) return -1;
  int status = 0;
  while (::waitpid(pid, &status, 0) < 0) {
    if (errno != EINTR) return -1;
  }
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

}  // namespace

std::string assembleVideo(const std::string& dir, double fps) {
  // ffmpeg is run directly (posix_spawnp), not through sh -c: a folder name
  // with a quote broke the command line, and a long one was cut at 1 KiB.
  char rate[32];
  std::snprintf(rate, sizeof rate, "%g", fps);
  const std::string tmp = dir + "/run.tmp.mp4", video = dir + "/run.mp4";
  const int status = runProgram({"ffmpeg", "-y", "-nostdin", "-loglevel", "error", "-framerate", rate, "-i",
                                 dir + "/frame_%05d.png", "-c:v", "libx264", "-pix_fmt", "yuv420p", "-vf",
                                 "scale=trunc(iw/2)*2:trunc(ih/2)*2", tmp});
  if (status == -1) return "no video (ffmpeg not installed)";
  if (status != 0 || std::rename(tmp.c_str(), video.c_str()) != 0) {
    std::remove(tmp.c_str());
    return "the video failed (ffmpeg), frames kept";
  }
  return video;
}

RunScene::RunScene(const ScenarioRun& run) {
  const std::vector<std::string>& links = run.truck().links();
  for (const LinkVisual& lv : loadLinkVisuals(run.model())) {
    const std::size_t i = static_cast<std::size_t>(std::find(links.begin(), links.end(), lv.link) - links.begin());
    if (i < links.size()) visuals_.push_back({i, lv.mesh, lv.origin, lv.colour});
  }
  start_ = run.world().particles().x;
}

RenderScene RunScene::build(const ScenarioRun& run, const RunRenderOptions& o) const {
  RenderScene s;
  const World& w = run.world();
  const Particles& p = w.particles();
  double r_max = 0.0;
  for (double r : p.radius) r_max = std::max(r_max, r);
  const double top = colourTop(o, r_max);
  s.spheres.reserve(p.size());
  for (std::size_t i = 0; i < p.size(); ++i) {
    double value = 0.0;
    if (o.colour_by == "speed") value = p.v[i].norm();
    else if (o.colour_by == "radius") value = p.radius[i];
    else value = i < start_.size() ? (p.x[i] - start_[i]).norm() : 0.0;
    s.spheres.push_back({p.x[i], p.radius[i], colourRamp(value / top)});
  }
  for (const Visual& v : visuals_) s.meshes.push_back({v.mesh, run.truck().linkPose(w, v.link) * v.origin, v.colour});
  addBermLines(s, run.geometry(), run.partial().lines);
  const Vec3 c = w.body(run.truck().chassis()).pose.pos;
  s.terrain_centre = Vec3(std::round(0.5 * c.x()), std::round(c.y()), 0.0);
  return s;
}

Camera RunScene::camera(const ScenarioRun& run, const std::string& preset, int width, int height) const {
  const Body& ch = run.world().body(run.truck().chassis());
  return presetCamera(preset, ch.pose.pos, ch.v, width, height);
}

FrameRecorder::FrameRecorder(const std::string& dir, const ScenarioRun& run, const RunRenderOptions& o)
    : dir_(dir), o_(o), scene_(run), renderer_(o.width, o.height, o.samples) {
  validate(o);
  makeDirectories(dir);
  first_z_.assign(run.tyres().size(), NAN);
  if (o.overlay) font_ = std::make_unique<TextOverlay>(std::max(10, o.height / 36));
}

void FrameRecorder::drawOverlay(Image& img, const ScenarioRun& run) const {
  if (!font_) return;
  const ScenarioSpec& s = run.spec();
  const ScenarioResult& r = run.partial();
  const World& w = run.world();
  const int px = font_->pixelHeight();
  double climb = 0.0;
  for (std::size_t k = 0; k < first_z_.size(); ++k)
    if (!std::isnan(first_z_[k])) climb = std::max(climb, w.body(run.tyres()[k]).pose.pos.z() - first_z_[k]);
  char l1[256], l2[256];
  std::snprintf(l1, sizeof l1, "%s  |  %s H %.2f m  |  %.1f km/h, beta %.0f deg  |  %s, %zu particles",
                scenarioFacts(s.scenario).title, run.geometry().type.c_str(),
                run.geometry().height, s.speed_kmh, r.angle_deg, s.resolution.c_str(), w.particles().size());
  std::snprintf(l2, sizeof l2, "t = %.2f s   truck %.1f km/h   wheel climb %.2f m", run.time(),
                3.6 * w.body(run.truck().chassis()).v.norm(), climb);
  const int pw = std::max(font_->width(l1), font_->width(l2)) + 2 * px / 2;
  fillRect(img, px / 2, px / 2, pw, 3 * px, Vec3(0, 0, 0), 0.45);
  font_->draw(img, px, px / 2 + px + px / 6, l1, Vec3(1, 1, 1));
  font_->draw(img, px, px / 2 + 2 * px + px / 2, l2, Vec3(1, 1, 1));
  const std::string unit = o_.colour_by == "speed" ? "speed (m/s)"
                           : o_.colour_by == "radius" ? "radius (m)"
                                                      : "displacement (m)";
  double r_max = 0.0;
  for (double rr : w.particles().radius) r_max = std::max(r_max, rr);
  const double top = colourTop(o_, r_max);
  char hi[32];
  std::snprintf(hi, sizeof hi, "%.2g", top);
  const int bh = img.height / 3, bw = std::max(8, px);
  drawColourBar(img, *font_, img.width - bw - 4 * px, img.height - bh - 2 * px, bw, bh, unit, "0", hi);
}

FrameRecorder::~FrameRecorder() = default;

Image FrameRecorder::renderNow(const ScenarioRun& run) {
  const auto t0 = std::chrono::steady_clock::now();
  Camera cam;
  if (o_.camera == "free") {
    cam.eye = o_.eye;
    cam.target = o_.target;
    cam.width = o_.width;
    cam.height = o_.height;
    if (std::abs((o_.target - o_.eye).normalized().z()) > 0.999) cam.up = Vec3::UnitY();
  } else {
    cam = scene_.camera(run, o_.camera, o_.width, o_.height);
  }
  cam.fov_y_deg = o_.fov_deg;
  Image img = renderer_.render(scene_.build(run, o_), cam);
  drawOverlay(img, run);
  render_s_ += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  if (on_frame) on_frame(img, cam);
  return img;
}

void FrameRecorder::frame(const ScenarioRun& run) {
  const double t = run.time();
  if (t + 1e-9 < next_t_) return;
  next_t_ += 1.0 / o_.fps;
  Image img = renderNow(run);
  char name[64];
  std::snprintf(name, sizeof name, "/frame_%05d.png", frames_++);
  writePng(dir_ + name, img);
  // Key frames: the last frame before the first berm contact, the frame of
  // the largest wheel climb.
  const std::vector<bool>& touch = run.tyreContacts();
  double climb = -1.0;
  for (std::size_t k = 0; k < touch.size(); ++k) {
    const double z = run.world().body(run.tyres()[k]).pose.pos.z();
    if (touch[k] && std::isnan(first_z_[k])) first_z_[k] = z;
    if (!std::isnan(first_z_[k])) climb = std::max(climb, z - first_z_[k]);
  }
  const bool contact = std::any_of(first_z_.begin(), first_z_.end(), [](double z) { return !std::isnan(z); });
  if (!contact) last_before_contact_ = img;
  if (contact && !contact_seen_ && !last_before_contact_.rgba.empty())
    writePng(dir_ + "/key_before_contact.png", last_before_contact_);
  contact_seen_ = contact_seen_ || contact;
  if (contact && climb > max_climb_m_) {
    max_climb_m_ = climb;
    max_climb_ = std::move(img);
  }
}

std::string FrameRecorder::finish(const ScenarioRun& run) {
  const Image last = renderNow(run);
  writePng(dir_ + "/key_final.png", last);
  if (!max_climb_.rgba.empty()) writePng(dir_ + "/key_max_climb.png", max_climb_);
  if (!contact_seen_ && !last_before_contact_.rgba.empty()) writePng(dir_ + "/key_before_contact.png", last_before_contact_);
  const std::string video = o_.video && frames_ > 0 ? assembleVideo(dir_, o_.fps) : "no video";
  char line[512];
  std::snprintf(line, sizeof line, "%d frames (%.2f s per frame), key frames key_before_contact.png, key_max_climb.png, "
                "key_final.png in %s; %s", frames_, frames_ ? render_s_ / (frames_ + 1) : render_s_, dir_.c_str(), video.c_str());
  return line;
}

}  // namespace berm_sim
