#pragma once
// Camera renderer of the simulated world: the view of one rover camera as the
// sensor delivers it (raw Bayer like the Firefly MV, or the frame's format),
// plus the ground truth of which samples and confusers it shows where.
//
//   auto scene = std::make_shared<const CameraScene>(world);          // once per world
//   CameraRenderer front(scene, spec);                                   // once per camera
//   front.Render(world_from_base, &frame, &truth);                       // per frame
//
// Frames. World: x east, y north, z up (hal/sim/world/world.hpp). Rover
// base_link and the camera body (SimCameraSpec::mount, relative to base_link):
// ROS, x forward, y left, z up. The optical frame the intrinsics apply to: z
// forward, x right, y down (the body frame turned; no extra mount angle).
// Pinhole model without distortion, OpenCV pixel convention: pixel (u, v) has
// its centre at integer coordinates, u = f x / z + cx, v = f y / z + cy.
//
// Radiometry. Surfaces carry the sRGB base colours of PropertiesOf(); a
// horizontal surface lit by the sun at 45 degrees elevation plus sky light
// reads its base colour at the reference exposure (CameraRenderOptions). The
// sensor is linear: the signal scales with exposure_s x 10^(gain_db / 20) and
// clips at 255. Shot noise (full_well_electrons at 255 DN) and read noise are
// drawn per pixel from a counter-based generator keyed by the noise seed, the
// camera's device name and the frame time, so a frame is a pure function of
// (scene, spec, options, pose, frame time, exposure, gain).
//
// Ground truth (FrameTruth): from the renderer's own z-buffer and object-id
// buffer, noise-free; only visible pixels count, so a fully occluded sample is
// not listed.
//
// Threads: a CameraScene may be shared by renderers on any threads; its one
// change, SetObjectHidden, waits for renderings in progress and bumps the
// scene's version. One CameraRenderer is used by one thread at a time (it owns
// its frame buffers). Render allocates nothing after the first call for a given
// frame size. The World must outlive the scene.

#include <Eigen/Geometry>
#include <cstdint>
#include <atomic>
#include <memory>
#include <shared_mutex>
#include <string>
#include <utility>
#include <vector>

#include "hal/camera.hpp"
#include "hal/sim/world/geometry.hpp"
#include "hal/sim/world/world.hpp"

namespace forager::hal::sim {

namespace camera_internal {
struct SceneData;
}

// One rover camera: where it is and how it projects (config/rover.yaml cameras.*).
struct SimCameraSpec {
    std::string device = "sim:front";  // the SimCameraSources name
    int width_px = 640;
    int height_px = 480;
    double focal_length_px = 600.0;
    double principal_x_px = 320.0;
    double principal_y_px = 240.0;
    Mount mount{0.3, 0.0, 0.9, 0.0, 0.6, 0.0};  // camera body in base_link
};

// World-level appearance: lighting, sky and the procedural ground textures.
struct CameraSceneOptions {
    std::uint64_t texture_seed = 0;  // 0: derived from the world's seed
    double ambient_fraction = 0.36;  // share of sky light in the irradiance of a sunlit surface
    double haze_distance_m = 1200.0;  // aerial perspective: half the contrast is lost at ~0.7 x this
    bool shadows = true;              // objects' shadows on the ground and on each other
    // Object colours replaced (tests, data-set variation): (object index, colour).
    std::vector<std::pair<std::uint32_t, Rgb>> object_colours;
};

struct CameraRenderOptions {
    std::uint64_t noise_seed = 1;
    bool noise = true;
    double reference_exposure_s = 0.004;  // exposure at which base colours read as themselves
    double full_well_electrons = 10000.0;  // electrons at 255 DN, 0 dB
    double read_noise_electrons = 20.0;
    double vignetting = 0.12;  // relative signal loss in the image corners
    double max_range_m = 1500.0;  // terrain farther than this shows as sky
};

// A sample or confuser seen in a frame.
struct VisibleObject {
    std::uint32_t object = 0;  // index into World::objects()
    ObjectKind kind = ObjectKind::kSample;
    SampleClass sample_class = SampleClass::kHook;          // kind == kSample
    ConfuserClass confuser_class = ConfuserClass::kFlower;  // kind == kConfuser
    // Bounding box of the visible pixels, inclusive, in pixel coordinates.
    int x_min = 0, y_min = 0, x_max = 0, y_max = 0;
    double centroid_x_px = 0.0, centroid_y_px = 0.0;  // mean of the visible pixels
    int pixel_count = 0;
    double range_m = 0.0;  // camera centre to the object's centre
};

struct FrameTruth {
    MonotonicTime time{};
    Eigen::Isometry3d world_from_optical = Eigen::Isometry3d::Identity();
    std::vector<VisibleObject> objects;  // samples first, then confusers, each by object index
};

// The renderable form of a World: primitives, texture and shadow indices.
class CameraScene {
  public:
    explicit CameraScene(const World& world, const CameraSceneOptions& options = {});
    ~CameraScene();
    CameraScene(const CameraScene&) = delete;
    CameraScene& operator=(const CameraScene&) = delete;

    const World& world() const;
    const camera_internal::SceneData& data() const { return *data_; }
    // Takes an object out of (or back into) every view and shadow: a sample
    // the collector picked up. Waits for renderings in progress on other
    // threads; the renderings after it see the change.
    void SetObjectHidden(std::uint32_t object, bool hidden);
    // Counts the changes (SetObjectHidden calls that changed something).
    std::uint64_t version() const { return version_.load(std::memory_order_acquire); }
    // Held by a rendering for its whole length.
    std::shared_lock<std::shared_mutex> LockForRendering() const {
        return std::shared_lock<std::shared_mutex>(mutex_);
    }

  private:
    std::unique_ptr<camera_internal::SceneData> data_;
    mutable std::shared_mutex mutex_;
    std::atomic<std::uint64_t> version_{0};
};

class CameraRenderer {
  public:
    CameraRenderer(std::shared_ptr<const CameraScene> scene, const SimCameraSpec& spec,
                   const CameraRenderOptions& options = {});
    ~CameraRenderer();
    CameraRenderer(const CameraRenderer&) = delete;
    CameraRenderer& operator=(const CameraRenderer&) = delete;

    // Renders the view with the rover at world_from_base. `frame` comes sized
    // and stamped (pixels of stride x height bytes, width, height, format,
    // time, exposure_s, gain_db, as SimCamera::Grab fills it); only pixels
    // are written; the spec's intrinsics apply to whatever size the frame
    // has. A frame smaller than 2 x 2, with a short buffer or an odd YUYV
    // width, or a pose that is not finite, is left untouched and false
    // returned. `truth` may be null.
    bool Render(const Eigen::Isometry3d& world_from_base, CameraFrame* frame,
                FrameTruth* truth = nullptr);
    // The same with the camera body pose given directly (its mount ignored).
    bool RenderFromCamera(const Eigen::Isometry3d& world_from_camera, CameraFrame* frame,
                          FrameTruth* truth = nullptr);

    // Camera body in the world for a rover pose.
    Eigen::Isometry3d WorldFromCamera(const Eigen::Isometry3d& world_from_base) const;
    // Pinhole projection of a world point seen from world_from_camera (body
    // frame); false when it is not in front of the camera.
    bool Project(const Eigen::Isometry3d& world_from_camera, const Eigen::Vector3d& point_world,
                 Eigen::Vector2d* pixel) const;

    const SimCameraSpec& spec() const { return spec_; }
    const CameraRenderOptions& options() const { return options_; }
    // Distance along each pixel's ray to the nearest surface of the last
    // frame (infinity for sky), row-major.
    const std::vector<float>& depth() const { return depth_; }
    // The scene's version() the last frame was rendered under.
    std::uint64_t rendered_scene_version() const { return rendered_scene_version_; }

  private:
    void RenderObjects(const Eigen::Matrix3f& r_world_optical, const Eigen::Vector3f& origin);
    void RenderGroundAndSky(const Eigen::Matrix3f& r_world_optical, const Eigen::Vector3f& origin);
    void WriteSensor(CameraFrame* frame) const;
    void CollectTruth(const Eigen::Vector3f& origin, FrameTruth* truth);

    std::shared_ptr<const CameraScene> scene_;
    SimCameraSpec spec_;
    CameraRenderOptions options_;
    std::uint64_t camera_stream_ = 0;    // noise stream from the device name
    std::uint64_t rendered_scene_version_ = 0;
    int width_ = 0;
    int height_ = 0;
    std::vector<float> rays_;            // unit optical-frame ray per pixel, xyz
    std::vector<float> ray_x_, ray_y_, ray_z_;  // the same, one array per component
    std::vector<float> dither_;          // fixed per-pixel uniform [0, 1): texture LOD, edges
    std::vector<float> depth_;
    std::vector<std::int32_t> ids_;      // object index per pixel, -1 for ground and sky
    std::vector<float> colour_;          // radiance per pixel in DN at the reference exposure
    // Ground hits marched exactly on a grid of nodes every few pixels.
    int node_cols_ = 0;
    int node_rows_ = 0;
    std::vector<float> node_q_;      // 1 / (t r_z) per node; -1 for sky
    std::vector<float> node_sun_;    // sun visibility past large casters at the node's hit
    std::vector<float> column_weight_; // per pixel column: weight towards the next node column
    std::vector<std::uint32_t> visible_prims_;
    std::vector<std::int32_t> truth_slot_;  // per object: index into truth_acc_, -1 when none
    struct TruthAccumulator {
        std::uint32_t object = 0;
        int x_min = 0, y_min = 0, x_max = 0, y_max = 0;
        double sum_x = 0.0, sum_y = 0.0;
        int count = 0;
    };
    std::vector<TruthAccumulator> truth_acc_;
};

}  // namespace forager::hal::sim
