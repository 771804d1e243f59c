// The shipped models and the shipped cascade settings on views of the nsrrc
// field where the rover drove past a sample: frames rendered with the rover's
// front camera at poses the rover was truly at (whole nsrrc mission, seed 1,
// 1448.1-1448.7 s), the wood cube 3-4 m ahead on brown grass beside a
// green patch's edge. Presence detection rejected every frame of that pass;
// without it the cube is found. The mission starts an approach on three
// sightings, so the cube must be found in at least three of the four frames.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <memory>
#include <vector>

#include <Eigen/Geometry>

#include "drivers/camera/frame_conversion.hpp"
#include "hal/sim/camera/camera_renderer.hpp"
#include "hal/sim/world/world.hpp"
#include "hal/sim/world/world_config.hpp"
#include "mission/config/rover_config.hpp"
#include "mission/detector_models.hpp"
#include "mission/hal_factory.hpp"
#include "perception/cascade.hpp"

namespace {

using namespace forager;

struct MapPose {
    double x_m, y_m, yaw_rad;
};

// Map frame: the rover's start pose is the origin (mission/sim_truth.hpp).
Eigen::Isometry3d WorldFromBase(const hal::sim::World& world, const MapPose& p) {
    const hal::sim::Pose2 start = world.start_pose();
    const double c = std::cos(start.yaw_rad), s = std::sin(start.yaw_rad);
    const double x = start.x_m + c * p.x_m - s * p.y_m;
    const double y = start.y_m + s * p.x_m + c * p.y_m;
    Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
    t.linear() =
        Eigen::AngleAxisd(start.yaw_rad + p.yaw_rad, Eigen::Vector3d::UnitZ()).toRotationMatrix();
    t.translation() = Eigen::Vector3d(x, y, world.HeightAt(x, y));
    return t;
}

TEST(CascadeOnTheField, GivenTheShippedSettingsWhenTheRoverPassesAWoodCubeOnBrownGrassThenItIsFound) {
    const mission::RoverConfig config;
    hal::sim::WorldConfig world_config = hal::sim::LoadWorldConfig(
        std::string(FORAGER_SOURCE_DIR) + "/config/worlds/nsrrc.yaml");
    world_config.seed = 1;  // the mission's sim.seed
    const hal::sim::World world = hal::sim::GenerateWorld(world_config);

    std::string error;
    const auto models = mission::LoadDetectorModels(mission::DefaultModelsDir(), &error);
    ASSERT_TRUE(models) << error;
    // As the rover builds its cascades (mission/autonomy.cpp).
    perception::DetectionCascade cascade(mission::CascadeParamsFromConfig(config.perception),
                                         models->classifier, models->presence);

    const mission::CameraSection& front = config.cameras[0];
    const drivers::camera::CameraModel camera = mission::CameraModelFromConfig(front);
    auto scene = std::make_shared<const hal::sim::CameraScene>(world);
    hal::sim::CameraRenderer renderer(scene, mission::SimCameraSpecOf(front));

    const std::vector<MapPose> poses = {{169.593, 99.205, 0.901},
                                        {169.809, 99.502, 0.937},
                                        {170.025, 99.798, 0.974},
                                        {170.234, 100.119, 0.995}};
    int frames_with_wood = 0, found = 0;
    for (std::size_t i = 0; i < poses.size(); ++i) {
        hal::CameraFrame frame;
        frame.width = front.width_px;
        frame.height = front.height_px;
        frame.stride = static_cast<std::size_t>(front.width_px);
        frame.format = hal::PixelFormat::kBayerRG8;
        frame.pixels.assign(frame.stride * static_cast<std::size_t>(frame.height), 0);
        frame.time = TimeFromSeconds(1448.1 + 0.2 * static_cast<double>(i));
        frame.exposure_s = front.exposure_s;
        hal::sim::FrameTruth truth;
        ASSERT_TRUE(renderer.Render(WorldFromBase(world, poses[i]), &frame, &truth));
        const hal::sim::VisibleObject* wood = nullptr;
        for (const auto& o : truth.objects) {
            if (o.kind == hal::sim::ObjectKind::kSample &&
                o.sample_class == hal::sim::SampleClass::kWood && o.pixel_count >= 300) {
                wood = &o;
            }
        }
        ASSERT_NE(wood, nullptr) << "frame " << i << ": the wood cube is not in view";
        ++frames_with_wood;

        cv::Mat bgr;
        ASSERT_EQ(drivers::camera::ConvertToBgr(frame, &bgr), drivers::camera::ConvertStatus::kOk);
        std::vector<perception::Detection> detections;
        perception::CascadeTrace trace;
        cascade.Detect(bgr, 0, camera, &detections, &trace);
        bool hit = false;
        for (const perception::Detection& d : detections) {
            const double off_px = std::hypot(d.centre_px.x() - wood->centroid_x_px,
                                             d.centre_px.y() - wood->centroid_y_px);
            if (d.detection_class == perception::DetectionClass::kWood && off_px <= 20.0 &&
                d.probability >= config.perception.min_probability) {
                hit = true;
            }
        }
        std::printf("frame %zu: wood %d px at (%.0f, %.0f), %.1f m; presence %s (g %.1f); %zu "
                    "candidates; %s\n",
                    i, wood->pixel_count, wood->centroid_x_px, wood->centroid_y_px, wood->range_m,
                    trace.presence_ran ? (trace.presence.present ? "yes" : "no") : "not run",
                    trace.presence.discriminant, trace.candidates.size(),
                    hit ? "found" : "missed");
        if (hit) ++found;
    }
    EXPECT_EQ(frames_with_wood, 4);
    EXPECT_GE(found, 3) << "the mission needs three sightings to start an approach";
}

}  // namespace
