#include "renderer.hpp"

#include <GL/osmesa.h>
#include <lodepng.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <stdexcept>
#include <string>

namespace softwalk::sim {

namespace {

constexpr double kDegToRad = M_PI / 180.0;
/// Geoms the scene can hold: the robot, its pads, the terrain, decorations.
constexpr int kMaxSceneGeoms = 4000;
constexpr int kMaxImageSidePx = 4096;

/// Single-quoted for /bin/sh.
std::string shellQuote(const std::string& s) {
  std::string q = "'";
  for (char c : s) {
    if (c == '\'')
      q += "'\\''";
    else
      q += c;
  }
  return q + "'";
}

bool haveProgram(const char* name) {
  const std::string cmd = std::string("command -v ") + name + " >/dev/null 2>&1";
  return std::system(cmd.c_str()) == 0;
}

}  // namespace

/// The OSMesa context and the colour buffer it draws into by default. MuJoCo renders into
/// its own offscreen framebuffer object; this buffer only has to exist.
struct Renderer::GlContext {
  OSMesaContext context = nullptr;
  std::vector<unsigned char> buffer;
  ~GlContext() {
    if (context) OSMesaDestroyContext(context);
  }
};

Renderer::Renderer() = default;

Renderer::~Renderer() {
  options_.write_gif = false;
  close();
}

void Renderer::open(const mjModel* m, int width_px, int height_px, const std::string& out_dir,
                    double fps) {
  RenderOptions o;
  o.width_px = width_px;
  o.height_px = height_px;
  o.out_dir = out_dir;
  o.fps = fps;
  open(m, o);
}

void Renderer::open(const mjModel* m, const RenderOptions& options) {
  if (isOpen()) throw std::logic_error("renderer: open() called twice without close()");
  if (!m) throw std::invalid_argument("renderer: no model");
  if (options.out_dir.empty()) throw std::invalid_argument("renderer: empty output directory");
  if (options.width_px <= 0 || options.height_px <= 0)
    throw std::invalid_argument("renderer: image size must be positive");
  if (options.width_px > kMaxImageSidePx || options.height_px > kMaxImageSidePx) {
    throw std::invalid_argument("renderer: image " + std::to_string(options.width_px) + "x" +
                                std::to_string(options.height_px) + " is larger than " +
                                std::to_string(kMaxImageSidePx) + " pixels a side");
  }
  if (options.multisamples < 0 || options.multisamples > 16)
    throw std::invalid_argument("renderer: multisamples must be in [0, 16]");
  if (!(options.fps > 0.0) || !std::isfinite(options.fps))
    throw std::invalid_argument("renderer: fps must be positive");
  if (!(options.camera_distance_m > 0.0)) throw std::invalid_argument("renderer: camera distance must be positive");
  if (!(options.inset_fraction >= 0.0 && options.inset_fraction < 1.0))
    throw std::invalid_argument("renderer: inset_fraction must be in [0, 1)");
  if (options.tracking_time_constant_s < 0.0)
    throw std::invalid_argument("renderer: tracking time constant must be >= 0");
  if (options.write_gif && !(options.gif_max_fps > 0.0))
    throw std::invalid_argument("renderer: gif_max_fps must be positive");

  int body = -1;
  if (options.tracked_body.empty()) {
    for (int j = 0; j < m->njnt; ++j) {
      if (m->jnt_type[j] == mjJNT_FREE) {
        body = m->jnt_bodyid[j];
        break;
      }
    }
    if (body < 0) body = m->nbody > 1 ? 1 : 0;  // fixed-base model: its first body
  } else {
    body = mj_name2id(m, mjOBJ_BODY, options.tracked_body.c_str());
    if (body < 0) throw std::invalid_argument("renderer: no body named '" + options.tracked_body + "'");
  }

  std::error_code ec;
  std::filesystem::create_directories(options.out_dir, ec);
  if (ec || !std::filesystem::is_directory(options.out_dir))
    throw std::runtime_error("renderer: cannot create directory " + options.out_dir + ": " + ec.message());

  auto gl = std::make_unique<GlContext>();
  // RGBA, 24-bit depth, 8-bit stencil, no accumulation buffer.
  gl->context = OSMesaCreateContextExt(OSMESA_RGBA, 24, 8, 0, nullptr);
  if (!gl->context) {
    throw std::runtime_error(
        "renderer: OSMesa could not create an OpenGL context (offscreen rendering needs Mesa's "
        "libOSMesa, Debian package libosmesa6)");
  }
  gl->buffer.resize(static_cast<size_t>(options.width_px) * static_cast<size_t>(options.height_px) * 4);
  if (!OSMesaMakeCurrent(gl->context, gl->buffer.data(), GL_UNSIGNED_BYTE, options.width_px,
                         options.height_px)) {
    throw std::runtime_error("renderer: OSMesaMakeCurrent failed");
  }

  options_ = options;
  tracked_body_ = body;
  scratch_ = mj_makeData(m);
  if (!scratch_) throw std::runtime_error("renderer: mj_makeData failed");

  mjv_defaultOption(&vis_options_);
  mjv_defaultScene(&scene_);
  mjv_makeScene(m, &scene_, kMaxSceneGeoms);
  scene_.flags[mjRND_SHADOW] = options.shadows ? 1 : 0;
  mjr_defaultContext(&context_);
  // mjr_makeContext raises mju_error when the GL lacks what MuJoCo needs; with the MuJoCo
  // HAL's handler installed that arrives here as std::runtime_error.
  //
  // The offscreen buffer's size and multisampling come from the model's <visual>; the
  // renderer sets its own in a shallow copy of the model struct (mjr_makeContext only
  // reads it; the arrays stay the simulation's, unchanged).
  mjModel render_model = *m;
  render_model.vis.global.offwidth = options.width_px;
  render_model.vis.global.offheight = options.height_px;
  render_model.vis.quality.offsamples = options.multisamples;
  try {
    mjr_makeContext(&render_model, &context_, mjFONTSCALE_100);
  } catch (...) {
    mjv_freeScene(&scene_);
    mj_deleteData(scratch_);
    scratch_ = nullptr;
    throw;
  }
  mjr_setBuffer(mjFB_OFFSCREEN, &context_);
  if (context_.currentBuffer != mjFB_OFFSCREEN) {
    mjr_freeContext(&context_);
    mjv_freeScene(&scene_);
    mj_deleteData(scratch_);
    scratch_ = nullptr;
    throw std::runtime_error("renderer: the GL context has no offscreen framebuffer");
  }

  mjv_defaultCamera(&camera_);
  camera_.type = mjCAMERA_FREE;
  camera_.distance = options.camera_distance_m;
  camera_.azimuth = options.camera_azimuth_deg;
  camera_.elevation = options.camera_elevation_deg;
  inset_camera_ = camera_;
  inset_camera_.distance = options.inset_distance_m;
  inset_camera_.azimuth = options.inset_azimuth_deg;
  inset_camera_.elevation = options.inset_elevation_deg;

  const size_t pixels = static_cast<size_t>(options.width_px) * static_cast<size_t>(options.height_px);
  rgb_.assign(3 * pixels, 0);
  rgb_gl_.assign(3 * pixels, 0);
  depth_gl_.assign(pixels, 1.0f);
  frames_ = 0;
  failed_ = false;
  have_filtered_ = false;
  render_wall_s_ = 0.0;
  png_wall_s_ = 0.0;
  error_.clear();
  frame_paths_.clear();
  gl_ = std::move(gl);
}

CaptureStatus Renderer::capture(const mjModel* m, const mjData* d) {
  if (!isOpen() || failed_) return failed_ ? CaptureStatus::Failed : CaptureStatus::NotDue;
  // Frame k is due at first + k / fps (a product, not a running sum: no drift).
  if (frames_ > 0 && d->time < first_frame_time_ + frames_ / options_.fps - 1e-9) return CaptureStatus::NotDue;
  const auto t0 = std::chrono::steady_clock::now();

  // Everything below works on the copy: mjv_updateScene may touch the mjData it is given
  // (its arena, warnings), and the simulation's must stay as it is.
  mj_copyData(scratch_, m, d);

  const double* p = scratch_->xpos + 3 * tracked_body_;
  if (!have_filtered_) {
    filtered_xy_[0] = p[0];
    filtered_xy_[1] = p[1];
    have_filtered_ = true;
    first_frame_time_ = d->time;
  } else {
    const double dt = d->time - last_frame_time_;
    const double tau = options_.tracking_time_constant_s;
    const double a = tau > 0.0 ? 1.0 - std::exp(-dt / tau) : 1.0;
    filtered_xy_[0] += a * (p[0] - filtered_xy_[0]);
    filtered_xy_[1] += a * (p[1] - filtered_xy_[1]);
  }
  last_frame_time_ = d->time;
  camera_.lookat[0] = filtered_xy_[0];
  camera_.lookat[1] = filtered_xy_[1];
  camera_.lookat[2] = options_.lookat_height_m;
  inset_camera_.lookat[0] = filtered_xy_[0];
  inset_camera_.lookat[1] = filtered_xy_[1];
  inset_camera_.lookat[2] = options_.inset_lookat_height_m;

  render(m);
  const auto t1 = std::chrono::steady_clock::now();
  const bool ok = writeFrame();
  png_wall_s_ += std::chrono::duration<double>(std::chrono::steady_clock::now() - t1).count();
  render_wall_s_ += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  if (!ok) {
    failed_ = true;
    return CaptureStatus::Failed;
  }
  ++frames_;
  return CaptureStatus::Written;
}

void Renderer::render(const mjModel* m) {
  mjv_updateScene(m, scratch_, &vis_options_, nullptr, &camera_, mjCAT_ALL, &scene_);
  // A key light from behind the camera, high on its left, so the sides of the feet and the
  // stones in front of them are lit (the model's sun is straight above, the headlight flat).
  if (scene_.nlight < mjMAXLIGHT) {
    mjvLight& key = scene_.lights[scene_.nlight++];
    key = mjvLight{};
    const double az = options_.camera_azimuth_deg * kDegToRad + 0.6;
    const float dir[3] = {static_cast<float>(std::cos(az)), static_cast<float>(std::sin(az)), -0.8f};
    const float norm = std::sqrt(dir[0] * dir[0] + dir[1] * dir[1] + dir[2] * dir[2]);
    for (int i = 0; i < 3; ++i) {
      key.dir[i] = dir[i] / norm;
      key.pos[i] = static_cast<float>(camera_.lookat[i]) - 3.0f * key.dir[i];
      key.diffuse[i] = 0.45f;
      key.specular[i] = 0.1f;
      key.ambient[i] = 0.0f;
    }
    key.attenuation[0] = 1.0f;
    key.cutoff = 180.0f;
    key.directional = 1;
    key.castshadow = 0;
  }
  const mjrRect viewport{0, 0, options_.width_px, options_.height_px};
  mjr_render(viewport, &scene_, &context_);
  main_gl_camera_ = scene_.camera[0];
  int u0 = 0, v0 = 0, w = 0, h = 0;
  insetRect(u0, v0, w, h);
  if (w > 0) {
    // Same geoms, another camera; a thin light frame around the close-up.
    mjv_updateCamera(m, scratch_, &inset_camera_, &scene_);
    const int b = 2;
    const mjrRect frame{u0 - b, options_.height_px - v0 - h - b, w + 2 * b, h + 2 * b};
    mjr_rectangle(frame, 0.9f, 0.9f, 0.9f, 1.0f);
    mjr_render(mjrRect{u0, options_.height_px - v0 - h, w, h}, &scene_, &context_);
  }
  mjr_readPixels(rgb_gl_.data(), depth_gl_.data(), viewport, &context_);
  // GL rows run from the bottom of the image.
  const size_t row = 3 * static_cast<size_t>(options_.width_px);
  for (int y = 0; y < options_.height_px; ++y) {
    std::copy_n(rgb_gl_.data() + row * static_cast<size_t>(options_.height_px - 1 - y), row,
                rgb_.data() + row * static_cast<size_t>(y));
  }
}

bool Renderer::writeFrame() {
  char name[32];
  std::snprintf(name, sizeof(name), "frame_%05d.png", frames_);
  const std::string path = (std::filesystem::path(options_.out_dir) / name).string();
  const unsigned err = lodepng_encode24_file(path.c_str(), rgb_.data(), static_cast<unsigned>(options_.width_px),
                                             static_cast<unsigned>(options_.height_px));
  if (err) {
    error_ = "renderer: cannot write " + path + ": " + lodepng_error_text(err);
    return false;
  }
  frame_paths_.push_back(path);
  return true;
}

double Renderer::lastDepthAt(int u_px, int v_px) const {
  if (!isOpen() || u_px < 0 || v_px < 0 || u_px >= options_.width_px || v_px >= options_.height_px) return NAN;
  const double z = depth_gl_[static_cast<size_t>(options_.height_px - 1 - v_px) * static_cast<size_t>(options_.width_px) +
                             static_cast<size_t>(u_px)];
  // Perspective depth buffer -> eye-space distance along the forward axis.
  const double n = main_gl_camera_.frustum_near, f = main_gl_camera_.frustum_far;
  return n * f / (f - z * (f - n));
}

bool Renderer::project(const double p_world[3], double& u_px, double& v_px, double& forward_m) const {
  // Both eyes of a mono scene are the same camera; mjr_render averages them.
  const mjvGLCamera& c = main_gl_camera_;
  const double fw[3] = {c.forward[0], c.forward[1], c.forward[2]};
  const double up[3] = {c.up[0], c.up[1], c.up[2]};
  const double right[3] = {fw[1] * up[2] - fw[2] * up[1], fw[2] * up[0] - fw[0] * up[2],
                           fw[0] * up[1] - fw[1] * up[0]};
  const double v[3] = {p_world[0] - c.pos[0], p_world[1] - c.pos[1], p_world[2] - c.pos[2]};
  const double z = v[0] * fw[0] + v[1] * fw[1] + v[2] * fw[2];
  if (!(z > 0.0)) return false;
  const double x = v[0] * right[0] + v[1] * right[1] + v[2] * right[2];
  const double y = v[0] * up[0] + v[1] * up[1] + v[2] * up[2];
  // Image of the point on the near plane, then the frustum mjr_render sets up: vertical
  // extent [bottom, top], horizontal half-width from the aspect ratio about center.
  const double n = c.frustum_near;
  const double xn = x * n / z, yn = y * n / z;
  const double aspect = static_cast<double>(options_.width_px) / options_.height_px;
  const double half_w = 0.5 * aspect * (c.frustum_top - c.frustum_bottom);
  const double left = c.frustum_center - half_w;
  u_px = (xn - left) / (2.0 * half_w) * options_.width_px;
  v_px = (c.frustum_top - yn) / (c.frustum_top - c.frustum_bottom) * options_.height_px;
  forward_m = z;
  return true;
}

void Renderer::insetRect(int& u0_px, int& v0_px, int& width_px, int& height_px) const {
  u0_px = v0_px = width_px = height_px = 0;
  if (!(options_.inset_fraction > 0.0)) return;
  // Upper right, where the sky usually is; the aspect ratio of the frame.
  width_px = static_cast<int>(options_.inset_fraction * options_.width_px);
  height_px = static_cast<int>(options_.inset_fraction * options_.height_px);
  const int margin = std::max(3, options_.width_px / 80);
  u0_px = options_.width_px - width_px - margin;
  v0_px = margin;
}

void Renderer::releaseGl() {
  if (!gl_) return;
  mjr_freeContext(&context_);
  mjv_freeScene(&scene_);
  if (scratch_) mj_deleteData(scratch_);
  scratch_ = nullptr;
  gl_.reset();
}

RenderSummary Renderer::close() {
  RenderSummary s;
  if (!isOpen()) return s;
  s.frames = frames_;
  s.render_wall_s = render_wall_s_;
  s.png_wall_s = png_wall_s_;
  releaseGl();
  if (!options_.write_gif) return s;
  if (frame_paths_.empty()) {
    s.message = "no frames, no GIF";
    return s;
  }
  if (!haveProgram("convert")) {
    s.message = "ImageMagick's convert is not installed (apt-get install imagemagick): the PNG frames "
                "are in " + options_.out_dir + ", no GIF";
    return s;
  }
  const auto t0 = std::chrono::steady_clock::now();
  // Every k-th frame, shown for k / fps of real time: the GIF plays at simulated speed.
  const int step = std::max(1, static_cast<int>(std::ceil(options_.fps / options_.gif_max_fps - 1e-9)));
  const int delay_cs = std::max(2, static_cast<int>(std::lround(100.0 * step / options_.fps)));
  // The frame names go on the command line: Debian's ImageMagick policy refuses @file lists.
  const std::string gif_path = (std::filesystem::path(options_.out_dir) / "walk.gif").string();
  std::string cmd = "convert -limit thread 1 -delay " + std::to_string(delay_cs) + " -loop 0";
  for (size_t i = 0; i < frame_paths_.size(); i += static_cast<size_t>(step)) cmd += " " + shellQuote(frame_paths_[i]);
  if (options_.gif_width_px > 0 && options_.gif_width_px < options_.width_px)
    cmd += " -resize " + std::to_string(options_.gif_width_px) + "x";
  // -fuzz: colours within 3 % count as unchanged between frames (half the file size).
  cmd += " -fuzz 3% -layers Optimize " + shellQuote(gif_path);
  const int rc = std::system(cmd.c_str());
  s.gif_wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  if (rc != 0) {
    s.message = "convert failed (exit " + std::to_string(rc) + "): the PNG frames are in " + options_.out_dir;
    return s;
  }
  s.gif_path = gif_path;
  return s;
}

}  // namespace softwalk::sim
