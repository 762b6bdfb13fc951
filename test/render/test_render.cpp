// The OSMesa renderer (issue #7, tests 1, 2 and 3, a box silhouette, overlay text):
// a known sphere's centre and background colours and its projected radius
// against the pinhole model, identical images for the same state.
#include <gtest/gtest.h>

#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <memory>
#include <string>

#include "berm_sim/assets/asset_error.h"
#include "berm_sim/core/world.h"
#include "berm_sim/render/image.h"
#include "berm_sim/render/overlay.h"
#include "berm_sim/render/renderer.h"
#include "berm_sim/render/run_frames.h"
#include "berm_sim/study/truck_scene.h"

namespace berm_sim {
namespace {

Camera testCamera() {
  Camera c;
  c.eye = Vec3(0, -10, 0);
  c.target = Vec3::Zero();
  c.up = Vec3::UnitZ();
  c.fov_y_deg = 40.0;
  c.width = 320;
  c.height = 240;
  return c;
}

RenderScene oneSphere() {
  RenderScene s;
  s.terrain = false;
  s.background = Vec3(0.1, 0.2, 0.3);
  s.spheres.push_back({Vec3::Zero(), 1.0, Vec3(0.8, 0.2, 0.1)});
  return s;
}

bool isBackground(const std::uint8_t* p, const Vec3& bg) {
  for (int k = 0; k < 3; ++k)
    if (std::abs(p[k] - std::lround(255.0 * bg[k])) > 1) return false;
  return true;
}

TEST(Render, KnownSphereColoursAndProjectedRadius) {
  Renderer r(320, 240, 1);
  const RenderScene scene = oneSphere();
  const Camera cam = testCamera();
  const Image img = r.render(scene, cam);
  ASSERT_EQ(img.width, 320);
  ASSERT_EQ(img.height, 240);
  // The centre: the normal faces the eye, view-space (0, 0, 1).
  const Vec3 expect = shade(Vec3(0.8, 0.2, 0.1), Vec3(0, 0, 1));
  const std::uint8_t* c = img.at(160, 120);
  for (int k = 0; k < 3; ++k) EXPECT_NEAR(c[k], 255.0 * expect[k], 2.0) << k;
  EXPECT_EQ(c[3], 255);
  EXPECT_TRUE(isBackground(img.at(3, 3), scene.background));
  EXPECT_TRUE(isBackground(img.at(316, 236), scene.background));
  // Projected radius: f r / sqrt(d^2 - r^2), f = H / (2 tan(fov / 2)).
  const double expect_r = cam.focalPx() * 1.0 / std::sqrt(100.0 - 1.0);
  int left = -1, right = -1, top = -1, bottom = -1;
  for (int x = 0; x < 320; ++x)
    if (!isBackground(img.at(x, 120), scene.background)) {
      if (left < 0) left = x;
      right = x;
    }
  for (int y = 0; y < 240; ++y)
    if (!isBackground(img.at(160, y), scene.background)) {
      if (top < 0) top = y;
      bottom = y;
    }
  EXPECT_NEAR(0.5 * (right - left + 1), expect_r, 2.0);
  EXPECT_NEAR(0.5 * (bottom - top + 1), expect_r, 2.0);
  EXPECT_NEAR(0.5 * (left + right + 1), 160.0, 1.0);
}

TEST(Render, SameStateGivesIdenticalImages) {
  RenderScene scene = oneSphere();
  scene.terrain = true;
  scene.terrain_centre = Vec3(0, 0, -1);
  for (int i = 0; i < 50; ++i)
    scene.spheres.push_back({Vec3(0.3 * (i % 7) - 1.0, 0.2 * (i % 5), 0.25 * (i / 7) - 1.0), 0.15 + 0.01 * i,
                             colourRamp(i / 50.0)});
  Renderer a(320, 240, 4);
  const Image i1 = a.render(scene, testCamera());
  const Image i2 = a.render(scene, testCamera());
  Renderer b(320, 240, 4);
  const Image i3 = b.render(scene, testCamera());
  EXPECT_EQ(i1.rgba, i2.rgba);
  EXPECT_EQ(i1.rgba, i3.rgba);
}

TEST(Render, MeshSilhouetteStaysInsideItsProjectedBounds) {
  // A 2 x 1 x 0.5 m box, turned and shifted.
  std::vector<double> v;
  for (int i = 0; i < 8; ++i) {
    v.push_back(i & 1 ? 1.0 : -1.0);
    v.push_back(i & 2 ? 0.5 : -0.5);
    v.push_back(i & 4 ? 0.25 : -0.25);
  }
  const std::vector<std::uint32_t> f = {0, 2, 1, 1, 2, 3, 4, 5, 6, 5, 7, 6, 0, 1, 4, 1, 5, 4,
                                        2, 6, 3, 3, 6, 7, 0, 4, 2, 2, 4, 6, 1, 3, 5, 3, 7, 5};
  auto box = std::make_shared<const TriMesh>(v, f);
  RenderScene scene;
  scene.terrain = false;
  scene.background = Vec3(0, 0, 0);
  MeshInstance m;
  m.mesh = box;
  m.pose.pos = Vec3(0.5, 1.0, 0.3);
  m.pose.rot = Quat(Eigen::AngleAxisd(0.6, Vec3(0.2, 0.3, 1.0).normalized()));
  m.colour = Vec3(1, 1, 1);
  scene.meshes.push_back(m);
  const Camera cam = testCamera();
  Renderer r(320, 240, 1);
  const Image img = r.render(scene, cam);
  double x0 = 1e9, x1 = -1e9, y0 = 1e9, y1 = -1e9;
  for (int i = 0; i < 8; ++i) {
    double x, y;
    ASSERT_TRUE(cam.project(m.pose.apply(box->vertex(i)), x, y));
    x0 = std::min(x0, x);
    x1 = std::max(x1, x);
    y0 = std::min(y0, y);
    y1 = std::max(y1, y);
  }
  int drawn = 0, outside = 0;
  for (int y = 0; y < 240; ++y)
    for (int x = 0; x < 320; ++x) {
      if (isBackground(img.at(x, y), scene.background)) continue;
      ++drawn;
      if (x + 0.5 < x0 - 1 || x + 0.5 > x1 + 1 || y + 0.5 < y0 - 1 || y + 0.5 > y1 + 1) ++outside;
    }
  EXPECT_GT(drawn, 500);
  EXPECT_EQ(outside, 0);
}

}  // namespace
}  // namespace berm_sim

namespace berm_sim {
namespace {

// Overlay text lands where it is drawn and nowhere else.
TEST(Render, OverlayTextDrawsInsideItsBox) {
  Image img;
  img.width = 200;
  img.height = 60;
  img.rgba.assign(200 * 60 * 4, 0);
  TextOverlay font(20);
  const std::string text = "t = 1.25 s";
  const int w = font.width(text);
  EXPECT_GT(w, 40);
  EXPECT_LT(w, 200);
  font.draw(img, 10, 40, text, Vec3(1, 1, 1));
  int lit = 0, outside = 0;
  for (int y = 0; y < 60; ++y)
    for (int x = 0; x < 200; ++x) {
      if (img.at(x, y)[0] == 0) continue;
      ++lit;
      if (x < 9 || x > 10 + w + 2 || y < 40 - 22 || y > 40 + 6) ++outside;
    }
  EXPECT_GT(lit, 50);
  EXPECT_EQ(outside, 0);
  EXPECT_THROW(TextOverlay(20, "/nonexistent/font.ttf"), RenderError);
}

}  // namespace
}  // namespace berm_sim

namespace berm_sim {
namespace {

// Issue #7, test 2: the truck, drawn from its URDF visuals at the link
// frames, lies inside the projected bounding box of its bodies' collision
// shapes (computed by the physics, independently of the visuals and of the
// link frames).
TEST(Render, TruckSilhouetteInsideTheProjectedBoundsOfItsLinks) {
  TruckSceneOptions so;
  so.world = truckWorldSettings();
  TruckScene sc = makeTruckScene(so);
  RenderScene scene;
  scene.terrain = false;
  scene.background = Vec3(0, 0, 0);
  const std::vector<std::string>& links = sc.truck.links();
  for (const LinkVisual& v : loadLinkVisuals(sc.model)) {
    const std::size_t i = static_cast<std::size_t>(std::find(links.begin(), links.end(), v.link) - links.begin());
    ASSERT_LT(i, links.size()) << v.link;
    scene.meshes.push_back({v.mesh, sc.truck.linkPose(*sc.world, i) * v.origin, Vec3(1, 1, 1)});
  }
  ASSERT_GE(scene.meshes.size(), 10u);
  Aabb box;
  for (std::uint32_t b : sc.truck.bodies()) {
    const Body& body = sc.world->body(b);
    for (std::uint32_t si : body.shapes) {
      const Shape& s = sc.world->shapes()[si];
      box.grow(shapeBounds(s, body.pose * s.local));
    }
  }
  const Vec3 c = 0.5 * (box.lo + box.hi);
  Camera cam;
  cam.width = 480;
  cam.height = 320;
  cam.eye = c + Vec3(-22, -26, 12);
  cam.target = c;
  Renderer r(cam.width, cam.height, 1);
  const Image img = r.render(scene, cam);
  double x0 = 1e9, x1 = -1e9, y0 = 1e9, y1 = -1e9;
  for (int k = 0; k < 8; ++k) {
    const Vec3 p(k & 1 ? box.hi.x() : box.lo.x(), k & 2 ? box.hi.y() : box.lo.y(), k & 4 ? box.hi.z() : box.lo.z());
    double x, y;
    ASSERT_TRUE(cam.project(p, x, y));
    x0 = std::min(x0, x);
    x1 = std::max(x1, x);
    y0 = std::min(y0, y);
    y1 = std::max(y1, y);
  }
  int drawn = 0, outside = 0;
  for (int y = 0; y < cam.height; ++y)
    for (int x = 0; x < cam.width; ++x) {
      if (isBackground(img.at(x, y), scene.background)) continue;
      ++drawn;
      if (x + 0.5 < x0 - 2 || x + 0.5 > x1 + 2 || y + 0.5 < y0 - 2 || y + 0.5 > y1 + 2) ++outside;
    }
  // The truck fills a good part of its box and does not leave it.
  EXPECT_GT(drawn, 0.2 * (x1 - x0) * (y1 - y0));
  EXPECT_EQ(outside, 0);
}

// Issue #30: writePng wrote through a predictable "<file>.tmp.<pid>" opened
// with fopen("wb"), so a symlink planted at that name made it overwrite the
// file the link pointed at. It now goes through writeFileAtomically (mkstemp).
TEST(Render, WritePngDoesNotFollowASymlinkPlantedAtTheOldTemporaryName) {
  namespace fs = std::filesystem;
  const fs::path dir = fs::path(::testing::TempDir()) / ("render_png_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  const std::string file = (dir / "frame.png").string();
  const std::string victim = (dir / "victim.txt").string();
  std::ofstream(victim) << "keep";
  const std::string planted = file + ".tmp." + std::to_string(::getpid());
  fs::create_symlink(victim, planted);
  Image img;
  img.width = 3;
  img.height = 2;
  img.rgba.assign(4 * 3 * 2, 200);
  writePng(file, img);
  std::ifstream v(victim);
  const std::string kept((std::istreambuf_iterator<char>(v)), {});
  EXPECT_EQ(kept, "keep");
  EXPECT_TRUE(fs::is_symlink(planted));
  EXPECT_FALSE(fs::is_symlink(file));
  std::ifstream in(file, std::ios::binary);
  char sig[8] = {};
  in.read(sig, 8);
  EXPECT_EQ(std::memcmp(sig, "\x89PNG\r\n\x1a\n", 8), 0);
  struct stat sb;
  ASSERT_EQ(::stat(file.c_str(), &sb), 0);
  EXPECT_EQ(sb.st_mode & 0777, 0644u);
  // The two files and the planted link: no temporary left.
  std::size_t entries = 0;
  for (auto it = fs::directory_iterator(dir); it != fs::directory_iterator(); ++it) ++entries;
  EXPECT_EQ(entries, 3u);
  // A bad image is refused and leaves the file as it was.
  const std::uintmax_t size = fs::file_size(file);
  Image bad;
  bad.width = 2;
  EXPECT_THROW(writePng(file, bad), AssetError);
  EXPECT_EQ(fs::file_size(file), size);
  fs::remove_all(dir);
}

// The video is assembled by running ffmpeg without a shell (#30): a frames
// folder with a quote in its name (berm_sim run --out "it's") broke the
// sh -c command line, and the video failed.
TEST(Render, AssembleVideoTakesAFolderNameWithAQuote) {
  namespace fs = std::filesystem;
  if (std::system("command -v ffmpeg > /dev/null 2>&1") != 0) GTEST_SKIP() << "ffmpeg is not installed";
  const fs::path dir = fs::path(::testing::TempDir()) / ("it's a \"run\" " + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  Image img;
  img.width = 16;
  img.height = 16;
  img.rgba.assign(4 * 16 * 16, 120);
  writePng((dir / "frame_00000.png").string(), img);
  writePng((dir / "frame_00001.png").string(), img);
  EXPECT_EQ(assembleVideo(dir.string(), 10.0), (dir / "run.mp4").string());
  EXPECT_GT(fs::file_size(dir / "run.mp4"), 0u);
  EXPECT_FALSE(fs::exists(dir / "run.tmp.mp4"));
  fs::remove_all(dir);
}

}  // namespace
}  // namespace berm_sim
