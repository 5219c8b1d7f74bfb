// Offscreen pictures of a simulation run: PNG frames at a fixed rate of simulated time and an
// animated GIF of them, seen by a camera that follows the robot.
//
// The renderer never writes the simulation's mjData: capture() copies it into a scratch
// mjData of its own (mj_copyData) and builds the scene from the copy, because
// mjv_updateScene takes a non-const mjData. A run with rendering therefore gives the same
// states, bit for bit, as one without (test/sim/renderer_test.cpp checks it).
//
// GL: OSMesa (Mesa's software rasteriser, llvmpipe on CPU), so no display or GPU is needed.
// The offscreen buffer is sized to the image, whatever the model's <visual> says.
//
// Not real-time code: open() allocates and creates files, capture() renders, encodes and
// writes a PNG when a frame is due. It belongs in the harness, never in the control tick.
#pragma once

#include <mujoco/mujoco.h>

#include <memory>
#include <string>
#include <vector>

namespace softwalk::sim {

struct RenderOptions {
  std::string out_dir;      ///< created if missing; frames are out_dir/frame_NNNNN.png
  int width_px = 640;
  int height_px = 480;
  double fps = 10.0;        ///< frames per second of simulated time

  /// Body the camera follows; empty: the body of the model's first free joint (the base).
  std::string tracked_body;
  /// Camera about the followed point, MuJoCo's free-camera convention: azimuth 0 looks
  /// along world +x, 90 along +y; negative elevation looks down. The default looks from
  /// the front right of a robot walking along +x, low, so the soles and the stones show.
  double camera_distance_m = 2.5;
  double camera_azimuth_deg = 140.0;
  double camera_elevation_deg = -8.0;
  /// Height of the point looked at above the world's z = 0 (not above the base, so the
  /// camera does not bob with the pelvis).
  double lookat_height_m = 0.72;
  /// A close-up of the feet in the upper right corner of each frame: the soles on the
  /// stones, from low in front. Fraction of the image width; 0: no inset.
  double inset_fraction = 0.42;
  double inset_distance_m = 0.65;
  double inset_azimuth_deg = 160.0;
  double inset_elevation_deg = -9.0;
  double inset_lookat_height_m = 0.03;
  /// The followed point is the tracked body's horizontal position through a first-order
  /// low-pass of this time constant (simulated time): the camera follows the walk, not the
  /// lateral sway of every step. 0: rigidly attached.
  double tracking_time_constant_s = 0.6;

  /// Shadows cost a depth pass over the whole scene (the gravel's height field is about
  /// half a million triangles) per view and frame; on a software GL that is most of the time.
  bool shadows = false;
  /// Multisample anti-aliasing of the offscreen buffer (0: none).
  int multisamples = 0;

  bool write_gif = true;    ///< close() assembles out_dir/walk.gif with ImageMagick's convert
  double gif_max_fps = 12.5;  ///< every k-th frame goes into the GIF so that it stays below this
  int gif_width_px = 480;     ///< the GIF is scaled down to this width (0: frame size)
};

/// What close() did.
struct RenderSummary {
  int frames = 0;                ///< PNG frames written
  double render_wall_s = 0.0;    ///< wall time spent in capture() (copy, render, read, PNG)
  double png_wall_s = 0.0;       ///< of which PNG encoding and writing
  double gif_wall_s = 0.0;       ///< wall time of the GIF assembly
  std::string gif_path;          ///< empty if no GIF was written
  std::string message;           ///< why there is no GIF, or empty
};

enum class CaptureStatus {
  NotDue,   ///< no frame at this time
  Written,  ///< a frame was rendered and written
  Failed,   ///< rendering or writing failed: see lastError(); later calls do nothing
};

class Renderer {
 public:
  Renderer();
  ~Renderer();
  Renderer(const Renderer&) = delete;
  Renderer& operator=(const Renderer&) = delete;

  /// Creates the GL context (OSMesa), the scene, the MuJoCo render context (which uploads
  /// the model's meshes, height fields and textures: call it after the model's height field
  /// data are final) and the output directory. Throws std::invalid_argument for bad options
  /// (size not in [1, 4096], fps <= 0, unknown tracked body) and
  /// std::runtime_error when no GL context can be made or the directory cannot be created.
  void open(const mjModel* m, const RenderOptions& options);
  /// Shorthand: default camera, given size, directory and rate.
  void open(const mjModel* m, int width_px, int height_px, const std::string& out_dir, double fps);
  bool isOpen() const { return gl_ != nullptr; }

  /// Call every control tick with the simulation's current state. Renders and writes a
  /// frame when one is due: the first call, then every 1/fps of d->time. Reads d only.
  CaptureStatus capture(const mjModel* m, const mjData* d);

  /// Writes the GIF (if asked for and ImageMagick's convert is on the PATH; otherwise the
  /// PNG frames stay and the summary says why), releases the GL resources. Safe to call
  /// twice; the destructor calls it without writing the GIF.
  RenderSummary close();

  int frameCount() const { return frames_; }
  const std::string& lastError() const { return error_; }
  const RenderOptions& options() const { return options_; }

  // ---- for tests: the last rendered frame ---------------------------------------------

  /// RGB, 3 bytes per pixel, rows from the top of the image.
  const std::vector<unsigned char>& lastRgb() const { return rgb_; }
  /// Distance along the camera's forward axis to the surface seen at pixel (u, v) of the
  /// last frame [m] (u from the left, v from the top), from the depth buffer.
  double lastDepthAt(int u_px, int v_px) const;
  /// Where a world point falls in the last frame: pixel coordinates (u from the left, v
  /// from the top) and its distance along the camera's forward axis. False if the point is
  /// behind the camera.
  bool project(const double p_world[3], double& u_px, double& v_px, double& forward_m) const;
  /// The point the camera looked at in the last frame (world).
  const double* lastLookat() const { return camera_.lookat; }
  /// The inset's rectangle in pixels, u from the left, v from the top (all 0: no inset).
  void insetRect(int& u0_px, int& v0_px, int& width_px, int& height_px) const;

 private:
  struct GlContext;

  void render(const mjModel* m);
  bool writeFrame();
  void releaseGl();

  RenderOptions options_;
  std::unique_ptr<GlContext> gl_;
  mjData* scratch_ = nullptr;  ///< copy of the simulation's mjData the scene is built from
  mjvScene scene_{};
  mjrContext context_{};
  mjvOption vis_options_{};
  mjvCamera camera_{};
  mjvCamera inset_camera_{};
  mjvGLCamera main_gl_camera_{};  ///< the main view's camera of the last frame (for project())
  int tracked_body_ = -1;
  bool have_filtered_ = false;
  double filtered_xy_[2] = {0.0, 0.0};
  double last_frame_time_ = 0.0;
  double first_frame_time_ = 0.0;
  int frames_ = 0;
  bool failed_ = false;
  double render_wall_s_ = 0.0;
  double png_wall_s_ = 0.0;
  std::string error_;
  std::vector<unsigned char> rgb_;        ///< top-down rows
  std::vector<unsigned char> rgb_gl_;     ///< bottom-up rows, as read from GL
  std::vector<float> depth_gl_;           ///< bottom-up rows, [0, 1]
  std::vector<std::string> frame_paths_;
};

}  // namespace softwalk::sim
