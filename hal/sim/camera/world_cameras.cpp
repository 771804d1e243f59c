#include "hal/sim/camera/world_cameras.hpp"

#include <cmath>
#include <memory>
#include <set>
#include <utility>

namespace forager::hal::sim {

Status RegisterWorldCameras(const World& world, const std::vector<SimCameraSpec>& cameras,
                            RoverPoseFunction pose_at, SimCameraSources* sources,
                            const WorldCameraOptions& options) {
    if (sources == nullptr) return Status::Error("RegisterWorldCameras: no camera sources given");
    if (!pose_at) return Status::Error("RegisterWorldCameras: no rover pose function given");
    std::set<std::string> names;
    for (const SimCameraSpec& c : cameras) {
        const std::string name = c.device.empty() ? "<unnamed>" : c.device;
        if (c.device.empty()) return Status::Error("sim camera with an empty device name");
        if (!names.insert(c.device).second) {
            return Status::Error("sim camera '" + name + "' configured twice");
        }
        if (c.width_px <= 1 || c.height_px <= 1) {
            return Status::Error("sim camera '" + name + "': width and height must be > 1 px");
        }
        if (!(c.focal_length_px > 0.0) || !std::isfinite(c.focal_length_px) ||
            !std::isfinite(c.principal_x_px) || !std::isfinite(c.principal_y_px)) {
            return Status::Error("sim camera '" + name +
                                 "': focal length must be > 0 px and the principal point finite");
        }
    }
    auto scene = std::make_shared<CameraScene>(world, options.scene);
    if (options.scene_out != nullptr) *options.scene_out = scene;
    auto shared_pose = std::make_shared<RoverPoseFunction>(std::move(pose_at));
    auto sink = std::make_shared<FrameTruthSink>(options.truth_sink);
    for (const SimCameraSpec& c : cameras) {
        auto renderer = std::make_shared<CameraRenderer>(scene, c, options.render);
        auto truth = std::make_shared<FrameTruth>();
        const std::string device = c.device;
        hal::SimPipelinedSource source;
        // The pose is read on the grabbing thread; the world is not thread-safe.
        source.prepare = [renderer, truth, shared_pose, sink](const CameraFrame& stamped) {
            const Eigen::Isometry3d world_from_base = (*shared_pose)(stamped.time);
            FrameTruth* truth_out = *sink ? truth.get() : nullptr;
            return SimFrameRendering([renderer, truth_out, world_from_base](CameraFrame* frame) {
                renderer->Render(world_from_base, frame, truth_out);
                return renderer->rendered_scene_version();
            });
        };
        if (*sink) {
            source.deliver = [truth, sink, device](const CameraFrame& frame) {
                (*sink)(device, frame, *truth);
            };
        }
        source.state_version = [scene] { return scene->version(); };
        sources->Register(device, std::move(source));
    }
    return Status::Ok();
}

}  // namespace forager::hal::sim
