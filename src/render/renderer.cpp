#include "berm_sim/render/renderer.h"

#define GL_GLEXT_PROTOTYPES
#include <GL/osmesa.h>
// osmesa.h includes GL/gl.h
#include <GL/glext.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <string>

namespace berm_sim {

namespace {

const char* kSphereVs = R"(#version 330 core
layout(location = 0) in vec2 corner;
layout(location = 1) in vec4 sphere;   // centre (world), radius
layout(location = 2) in vec3 colour;
uniform mat4 view;
uniform mat4 proj;
out vec3 v_pos;
flat out vec3 v_centre;
flat out float v_r;
flat out vec3 v_col;
void main() {
  vec3 c = (view * vec4(sphere.xyz, 1.0)).xyz;
  float r = sphere.w;
  float d = length(c);
  // The silhouette's radius on the plane through the centre facing the eye.
  float k = d > 1.001 * r ? d / sqrt(d * d - r * r) : 30.0;
  vec3 z = -c / d;
  vec3 x = normalize(cross(vec3(0.0, 1.0, 0.0), z));
  vec3 y = cross(z, x);
  vec3 p = c + (x * corner.x + y * corner.y) * (1.02 * r * k);
  v_pos = p;
  v_centre = c;
  v_r = r;
  v_col = colour;
  gl_Position = proj * vec4(p, 1.0);
}
)";

const char* kSphereFs = R"(#version 330 core
in vec3 v_pos;
flat in vec3 v_centre;
flat in float v_r;
flat in vec3 v_col;
uniform mat4 proj;
uniform vec3 light;
uniform float ambient;
out vec4 frag;
void main() {
  vec3 dir = normalize(v_pos);  // the eye ray (the eye is the origin)
  float b = dot(dir, v_centre);
  float disc = b * b - (dot(v_centre, v_centre) - v_r * v_r);
  if (disc < 0.0) discard;
  vec3 hit = dir * (b - sqrt(disc));
  vec3 n = (hit - v_centre) / v_r;
  frag = vec4(v_col * (ambient + (1.0 - ambient) * max(dot(n, light), 0.0)), 1.0);
  vec4 clip = proj * vec4(hit, 1.0);
  gl_FragDepth = 0.5 * (clip.z / clip.w) + 0.5;
}
)";

const char* kMeshVs = R"(#version 330 core
layout(location = 0) in vec3 pos;
layout(location = 1) in vec3 normal;
uniform mat4 view;
uniform mat4 proj;
uniform mat4 model;
out vec3 v_n;
void main() {
  v_n = mat3(view * model) * normal;
  gl_Position = proj * view * model * vec4(pos, 1.0);
}
)";

const char* kMeshFs = R"(#version 330 core
in vec3 v_n;
uniform vec3 colour;
uniform vec3 light;
uniform float ambient;
out vec4 frag;
void main() {
  vec3 n = normalize(v_n);
  if (!gl_FrontFacing) n = -n;
  frag = vec4(colour * (ambient + (1.0 - ambient) * max(dot(n, light), 0.0)), 1.0);
}
)";

const char* kLineVs = R"(#version 330 core
layout(location = 0) in vec3 pos;
layout(location = 1) in vec3 colour;
uniform mat4 view;
uniform mat4 proj;
out vec3 v_col;
void main() {
  v_col = colour;
  gl_Position = proj * view * vec4(pos, 1.0);
}
)";

const char* kLineFs = R"(#version 330 core
in vec3 v_col;
out vec4 frag;
void main() { frag = vec4(v_col, 1.0); }
)";

GLuint compile(GLenum type, const char* src) {
  const GLuint s = glCreateShader(type);
  glShaderSource(s, 1, &src, nullptr);
  glCompileShader(s);
  GLint ok = 0;
  glGetShaderiv(s, GL_COMPILE_STATUS, &ok);
  if (!ok) {
    char log[2048];
    glGetShaderInfoLog(s, sizeof log, nullptr, log);
    throw RenderError(std::string("renderer: a shader does not compile: ") + log);
  }
  return s;
}

GLuint program(const char* vs, const char* fs) {
  const GLuint p = glCreateProgram();
  const GLuint v = compile(GL_VERTEX_SHADER, vs), f = compile(GL_FRAGMENT_SHADER, fs);
  glAttachShader(p, v);
  glAttachShader(p, f);
  glLinkProgram(p);
  glDeleteShader(v);
  glDeleteShader(f);
  GLint ok = 0;
  glGetProgramiv(p, GL_LINK_STATUS, &ok);
  if (!ok) {
    char log[2048];
    glGetProgramInfoLog(p, sizeof log, nullptr, log);
    throw RenderError(std::string("renderer: a shader program does not link: ") + log);
  }
  return p;
}

void setMat(GLuint prog, const char* name, const Mat4& m) {
  const Eigen::Matrix4f f = m.cast<float>();  // column-major, as GL expects
  glUniformMatrix4fv(glGetUniformLocation(prog, name), 1, GL_FALSE, f.data());
}

void setVec(GLuint prog, const char* name, const Vec3& v) {
  glUniform3f(glGetUniformLocation(prog, name), static_cast<float>(v.x()), static_cast<float>(v.y()),
              static_cast<float>(v.z()));
}

struct GpuMesh {
  GLuint vao = 0, vbo = 0;
  GLsizei vertices = 0;
};

}  // namespace

Vec3 lightDirection() { return Vec3(0.3, 0.5, 1.0).normalized(); }

Vec3 shade(const Vec3& colour, const Vec3& n) {
  return colour * (kAmbient + (1.0 - kAmbient) * std::max(0.0, n.normalized().dot(lightDirection())));
}

Vec3 colourRamp(double t) {
  t = std::min(1.0, std::max(0.0, std::isfinite(t) ? t : 0.0));
  // Light enough at the low end to stand out against the terrain.
  static const Vec3 stops[5] = {Vec3(0.42, 0.50, 0.85), Vec3(0.20, 0.70, 0.75), Vec3(0.35, 0.80, 0.35),
                                Vec3(0.98, 0.85, 0.15), Vec3(0.90, 0.20, 0.10)};
  const double s = t * 4.0;
  const int i = std::min(3, static_cast<int>(s));
  return stops[i] + (stops[i + 1] - stops[i]) * (s - i);
}

struct Renderer::Impl {
  int w = 0, h = 0, samples = 1;
  OSMesaContext ctx = nullptr;
  std::vector<std::uint8_t> osmesa_buffer;
  GLuint ms_fbo = 0, ms_colour = 0, ms_depth = 0, fbo = 0, colour = 0;
  GLuint sphere_prog = 0, mesh_prog = 0, line_prog = 0;
  GLuint quad_vbo = 0, sphere_vao = 0, sphere_vbo = 0, line_vao = 0, line_vbo = 0;
  std::map<const TriMesh*, GpuMesh> meshes;
  std::vector<std::shared_ptr<const TriMesh>> keep;  // the uploaded meshes stay alive

  void current() {
    if (!OSMesaMakeCurrent(ctx, osmesa_buffer.data(), GL_UNSIGNED_BYTE, w, h))
      throw RenderError("renderer: OSMesaMakeCurrent failed");
  }

  GpuMesh& upload(const std::shared_ptr<const TriMesh>& m) {
    auto it = meshes.find(m.get());
    if (it != meshes.end()) return it->second;
    // Flat shading: three vertices per triangle, each with the face normal.
    std::vector<float> data;
    data.reserve(m->numTriangles() * 18);
    const std::vector<std::uint32_t>& idx = m->indices();
    for (std::size_t t = 0; t < m->numTriangles(); ++t) {
      const Vec3 a = m->vertex(idx[3 * t]), b = m->vertex(idx[3 * t + 1]), c = m->vertex(idx[3 * t + 2]);
      const Vec3 n = (b - a).cross(c - a).normalized();
      for (const Vec3* p : {&a, &b, &c})
        for (const Vec3& v : {*p, n})
          for (int k = 0; k < 3; ++k) data.push_back(static_cast<float>(v[k]));
    }
    GpuMesh g;
    glGenVertexArrays(1, &g.vao);
    glBindVertexArray(g.vao);
    glGenBuffers(1, &g.vbo);
    glBindBuffer(GL_ARRAY_BUFFER, g.vbo);
    glBufferData(GL_ARRAY_BUFFER, static_cast<GLsizeiptr>(data.size() * sizeof(float)), data.data(), GL_STATIC_DRAW);
    glEnableVertexAttribArray(0);
    glVertexAttribPointer(0, 3, GL_FLOAT, GL_FALSE, 6 * sizeof(float), nullptr);
    glEnableVertexAttribArray(1);
    glVertexAttribPointer(1, 3, GL_FLOAT, GL_FALSE, 6 * sizeof(float), reinterpret_cast<void*>(3 * sizeof(float)));
    g.vertices = static_cast<GLsizei>(data.size() / 6);
    keep.push_back(m);
    return meshes[m.get()] = g;
  }
};

Renderer::Renderer(int width, int height, int samples) : d_(std::make_unique<Impl>()) {
  if (width < 16 || height < 16 || width > 8192 || height > 8192)
    throw RenderError("renderer: the image size must be 16-8192 pixels a side");
  if (samples < 1 || samples > 16) throw RenderError("renderer: samples must be 1-16");
  Impl& I = *d_;
  I.w = width;
  I.h = height;
  I.samples = samples;
  const int attribs[] = {OSMESA_FORMAT, OSMESA_RGBA, OSMESA_DEPTH_BITS, 24, OSMESA_PROFILE, OSMESA_CORE_PROFILE,
                         OSMESA_CONTEXT_MAJOR_VERSION, 3, OSMESA_CONTEXT_MINOR_VERSION, 3, 0};
  I.ctx = OSMesaCreateContextAttribs(attribs, nullptr);
  if (!I.ctx) throw RenderError("renderer: OSMesa cannot create an OpenGL 3.3 core context");
  I.osmesa_buffer.assign(static_cast<std::size_t>(width) * height * 4, 0);
  I.current();

  // Multisampled colour and depth, resolved into a plain colour buffer.
  glGenFramebuffers(1, &I.ms_fbo);
  glBindFramebuffer(GL_FRAMEBUFFER, I.ms_fbo);
  glGenRenderbuffers(1, &I.ms_colour);
  glBindRenderbuffer(GL_RENDERBUFFER, I.ms_colour);
  glRenderbufferStorageMultisample(GL_RENDERBUFFER, samples > 1 ? samples : 0, GL_RGBA8, width, height);
  glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_RENDERBUFFER, I.ms_colour);
  glGenRenderbuffers(1, &I.ms_depth);
  glBindRenderbuffer(GL_RENDERBUFFER, I.ms_depth);
  glRenderbufferStorageMultisample(GL_RENDERBUFFER, samples > 1 ? samples : 0, GL_DEPTH_COMPONENT24, width, height);
  glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_DEPTH_ATTACHMENT, GL_RENDERBUFFER, I.ms_depth);
  if (glCheckFramebufferStatus(GL_FRAMEBUFFER) != GL_FRAMEBUFFER_COMPLETE)
    throw RenderError("renderer: the multisampled frame buffer is incomplete");
  glGenFramebuffers(1, &I.fbo);
  glBindFramebuffer(GL_FRAMEBUFFER, I.fbo);
  glGenRenderbuffers(1, &I.colour);
  glBindRenderbuffer(GL_RENDERBUFFER, I.colour);
  glRenderbufferStorage(GL_RENDERBUFFER, GL_RGBA8, width, height);
  glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_RENDERBUFFER, I.colour);
  if (glCheckFramebufferStatus(GL_FRAMEBUFFER) != GL_FRAMEBUFFER_COMPLETE)
    throw RenderError("renderer: the resolve frame buffer is incomplete");

  I.sphere_prog = program(kSphereVs, kSphereFs);
  I.mesh_prog = program(kMeshVs, kMeshFs);
  I.line_prog = program(kLineVs, kLineFs);

  glGenVertexArrays(1, &I.sphere_vao);
  glBindVertexArray(I.sphere_vao);
  const float quad[8] = {-1, -1, 1, -1, -1, 1, 1, 1};
  glGenBuffers(1, &I.quad_vbo);
  glBindBuffer(GL_ARRAY_BUFFER, I.quad_vbo);
  glBufferData(GL_ARRAY_BUFFER, sizeof quad, quad, GL_STATIC_DRAW);
  glEnableVertexAttribArray(0);
  glVertexAttribPointer(0, 2, GL_FLOAT, GL_FALSE, 0, nullptr);
  glGenBuffers(1, &I.sphere_vbo);
  glBindBuffer(GL_ARRAY_BUFFER, I.sphere_vbo);
  glEnableVertexAttribArray(1);
  glVertexAttribPointer(1, 4, GL_FLOAT, GL_FALSE, 7 * sizeof(float), nullptr);
  glVertexAttribDivisor(1, 1);
  glEnableVertexAttribArray(2);
  glVertexAttribPointer(2, 3, GL_FLOAT, GL_FALSE, 7 * sizeof(float), reinterpret_cast<void*>(4 * sizeof(float)));
  glVertexAttribDivisor(2, 1);

  glGenVertexArrays(1, &I.line_vao);
  glBindVertexArray(I.line_vao);
  glGenBuffers(1, &I.line_vbo);
  glBindBuffer(GL_ARRAY_BUFFER, I.line_vbo);
  glEnableVertexAttribArray(0);
  glVertexAttribPointer(0, 3, GL_FLOAT, GL_FALSE, 6 * sizeof(float), nullptr);
  glEnableVertexAttribArray(1);
  glVertexAttribPointer(1, 3, GL_FLOAT, GL_FALSE, 6 * sizeof(float), reinterpret_cast<void*>(3 * sizeof(float)));
  glBindVertexArray(0);
}

Renderer::~Renderer() {
  if (d_->ctx) OSMesaDestroyContext(d_->ctx);
}

int Renderer::width() const { return d_->w; }
int Renderer::height() const { return d_->h; }

Image Renderer::render(const RenderScene& scene, const Camera& cam_in) {
  Impl& I = *d_;
  I.current();
  Camera cam = cam_in;
  cam.width = I.w;
  cam.height = I.h;
  const Mat4 view = cam.view(), proj = cam.projection();
  const Vec3 light = lightDirection();

  glBindFramebuffer(GL_FRAMEBUFFER, I.ms_fbo);
  glViewport(0, 0, I.w, I.h);
  glClearColor(static_cast<float>(scene.background.x()), static_cast<float>(scene.background.y()),
               static_cast<float>(scene.background.z()), 1.0f);
  glClearDepth(1.0);
  glClear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);
  glEnable(GL_DEPTH_TEST);
  glDepthFunc(GL_LEQUAL);
  glDisable(GL_CULL_FACE);

  // Terrain (two triangles, as a mesh) and its grid (lines, just above it).
  std::vector<LineSegment> lines = scene.lines;
  if (scene.terrain) {
    glUseProgram(I.mesh_prog);
    setMat(I.mesh_prog, "view", view);
    setMat(I.mesh_prog, "proj", proj);
    setVec(I.mesh_prog, "light", light);
    glUniform1f(glGetUniformLocation(I.mesh_prog, "ambient"), static_cast<float>(kAmbient));
    static std::shared_ptr<const TriMesh> unit_square = std::make_shared<const TriMesh>(
        std::vector<double>{-1, -1, 0, 1, -1, 0, 1, 1, 0, -1, 1, 0}, std::vector<std::uint32_t>{0, 1, 2, 0, 2, 3});
    Mat4 model = Mat4::Identity();
    model(0, 0) = model(1, 1) = scene.terrain_half_size;
    model(0, 3) = scene.terrain_centre.x();
    model(1, 3) = scene.terrain_centre.y();
    setMat(I.mesh_prog, "model", model);
    setVec(I.mesh_prog, "colour", scene.terrain_colour);
    glEnable(GL_POLYGON_OFFSET_FILL);
    glPolygonOffset(1.0f, 1.0f);
    const GpuMesh& g = I.upload(unit_square);
    glBindVertexArray(g.vao);
    glDrawArrays(GL_TRIANGLES, 0, g.vertices);
    glDisable(GL_POLYGON_OFFSET_FILL);
    if (scene.grid_step > 0.0) {
      const double s = scene.grid_step, hs = scene.terrain_half_size;
      const Vec3 c = scene.terrain_centre;
      const Vec3 gc = scene.terrain_colour * 0.8;
      const int n = static_cast<int>(std::min(400.0, std::floor(hs / s)));
      for (int i = -n; i <= n; ++i) {
        const double x = std::round(c.x() / s) * s + i * s, y = std::round(c.y() / s) * s + i * s;
        lines.push_back({Vec3(x, c.y() - hs, 0.005), Vec3(x, c.y() + hs, 0.005), gc});
        lines.push_back({Vec3(c.x() - hs, y, 0.005), Vec3(c.x() + hs, y, 0.005), gc});
      }
    }
  }

  // Meshes.
  if (!scene.meshes.empty()) {
    glUseProgram(I.mesh_prog);
    setMat(I.mesh_prog, "view", view);
    setMat(I.mesh_prog, "proj", proj);
    setVec(I.mesh_prog, "light", light);
    glUniform1f(glGetUniformLocation(I.mesh_prog, "ambient"), static_cast<float>(kAmbient));
    for (const MeshInstance& m : scene.meshes) {
      if (!m.mesh) continue;
      Mat4 model = Mat4::Identity();
      model.block<3, 3>(0, 0) = m.pose.rot.normalized().toRotationMatrix();
      model.block<3, 1>(0, 3) = m.pose.pos;
      setMat(I.mesh_prog, "model", model);
      setVec(I.mesh_prog, "colour", m.colour);
      const GpuMesh& g = I.upload(m.mesh);
      glBindVertexArray(g.vao);
      glDrawArrays(GL_TRIANGLES, 0, g.vertices);
    }
  }

  // Spheres.
  if (!scene.spheres.empty()) {
    std::vector<float> inst;
    inst.reserve(scene.spheres.size() * 7);
    for (const SphereInstance& s : scene.spheres) {
      for (int k = 0; k < 3; ++k) inst.push_back(static_cast<float>(s.centre[k]));
      inst.push_back(static_cast<float>(s.radius));
      for (int k = 0; k < 3; ++k) inst.push_back(static_cast<float>(s.colour[k]));
    }
    glUseProgram(I.sphere_prog);
    setMat(I.sphere_prog, "view", view);
    setMat(I.sphere_prog, "proj", proj);
    setVec(I.sphere_prog, "light", light);
    glUniform1f(glGetUniformLocation(I.sphere_prog, "ambient"), static_cast<float>(kAmbient));
    glBindVertexArray(I.sphere_vao);
    glBindBuffer(GL_ARRAY_BUFFER, I.sphere_vbo);
    glBufferData(GL_ARRAY_BUFFER, static_cast<GLsizeiptr>(inst.size() * sizeof(float)), inst.data(), GL_STREAM_DRAW);
    glDrawArraysInstanced(GL_TRIANGLE_STRIP, 0, 4, static_cast<GLsizei>(scene.spheres.size()));
  }

  // Lines.
  if (!lines.empty()) {
    std::vector<float> v;
    v.reserve(lines.size() * 12);
    for (const LineSegment& l : lines)
      for (const Vec3* p : {&l.a, &l.b}) {
        for (int k = 0; k < 3; ++k) v.push_back(static_cast<float>((*p)[k]));
        for (int k = 0; k < 3; ++k) v.push_back(static_cast<float>(l.colour[k]));
      }
    glUseProgram(I.line_prog);
    setMat(I.line_prog, "view", view);
    setMat(I.line_prog, "proj", proj);
    glBindVertexArray(I.line_vao);
    glBindBuffer(GL_ARRAY_BUFFER, I.line_vbo);
    glBufferData(GL_ARRAY_BUFFER, static_cast<GLsizeiptr>(v.size() * sizeof(float)), v.data(), GL_STREAM_DRAW);
    glDrawArrays(GL_LINES, 0, static_cast<GLsizei>(lines.size() * 2));
  }

  // Resolve and read back (GL's rows run bottom-up).
  glBindFramebuffer(GL_READ_FRAMEBUFFER, I.ms_fbo);
  glBindFramebuffer(GL_DRAW_FRAMEBUFFER, I.fbo);
  glBlitFramebuffer(0, 0, I.w, I.h, 0, 0, I.w, I.h, GL_COLOR_BUFFER_BIT, GL_NEAREST);
  glBindFramebuffer(GL_READ_FRAMEBUFFER, I.fbo);
  Image img;
  img.width = I.w;
  img.height = I.h;
  std::vector<std::uint8_t> raw(static_cast<std::size_t>(I.w) * I.h * 4);
  glPixelStorei(GL_PACK_ALIGNMENT, 1);
  glReadPixels(0, 0, I.w, I.h, GL_RGBA, GL_UNSIGNED_BYTE, raw.data());
  glFinish();
  if (glGetError() != GL_NO_ERROR) throw RenderError("renderer: OpenGL reported an error while rendering");
  img.rgba.resize(raw.size());
  const std::size_t row = static_cast<std::size_t>(I.w) * 4;
  for (int y = 0; y < I.h; ++y)
    std::copy(raw.begin() + static_cast<std::ptrdiff_t>((I.h - 1 - y) * row),
              raw.begin() + static_cast<std::ptrdiff_t>((I.h - y) * row), img.rgba.begin() + static_cast<std::ptrdiff_t>(y * row));
  return img;
}

}  // namespace berm_sim
