#include "mission/hal_factory.hpp"

#include <filesystem>

#include "hal/linux/aravis_camera.hpp"
#include "hal/linux/linux_clock.hpp"
#include "hal/linux/realtime_executor.hpp"
#include "hal/linux/serial_port.hpp"
#include "hal/linux/socketcan_bus.hpp"
#include "hal/linux/udp_socket.hpp"
#include "hal/linux/v4l2_camera.hpp"
#include "hal/sim/camera/world_cameras.hpp"
#include "hal/sim/world/world_config.hpp"

namespace forager::mission {

Backend::~Backend() {
    if (!sim) return;
    for (auto& camera : sim->hal.cameras) {
        if (camera) camera->Stop();
    }
}

std::unique_ptr<Backend> MakeLinuxBackend(const RoverConfig& config,
                                          const LinuxBackendOptions& options) {
    auto backend = std::make_unique<Backend>();
    auto h = std::make_unique<hal::Hal>();
    h->clock = std::make_unique<hal::LinuxClock>();
    hal::RealtimeOptions rt;
    rt.use_realtime_priorities = config.hal.realtime_priorities;
    rt.lock_memory = config.hal.lock_memory;
    h->executor = std::make_unique<hal::RealtimeExecutor>(rt);
    h->lidar_data = std::make_unique<hal::LinuxUdpSocket>();
    h->lidar_position = std::make_unique<hal::LinuxUdpSocket>();
    h->imu = std::make_unique<hal::LinuxSerialPort>();
    h->motors = std::make_unique<hal::SocketCanBus>();
    for (const auto& camera : config.cameras) {
        if (!options.cameras) break;
        if (camera.device.rfind("/dev/video", 0) == 0) {
            h->cameras.push_back(std::make_unique<hal::V4L2Camera>());
        } else {
            h->cameras.push_back(std::make_unique<hal::AravisCamera>());
        }
    }
    backend->linux_hal = std::move(h);
    return backend;
}

std::string WorldFilePath(const std::string& name) {
    // A path names its file itself (test worlds live beside their tests).
    if (name.find('/') != std::string::npos) return name;
    const std::string file = name + ".yaml";
    for (const std::string& dir :
         {std::string("config/worlds/"), std::string(FORAGER_SOURCE_DIR "/config/worlds/"),
          std::string("/usr/share/forager/worlds/")}) {
        if (std::filesystem::exists(dir + file)) return dir + file;
    }
    return "config/worlds/" + file;
}

hal::sim::SimCameraSpec SimCameraSpecOf(const CameraSection& c) {
    hal::sim::SimCameraSpec spec;
    spec.device = c.device;
    spec.width_px = c.width_px;
    spec.height_px = c.height_px;
    spec.focal_length_px = c.focal_length_px;
    spec.principal_x_px = c.principal_x_px;
    spec.principal_y_px = c.principal_y_px;
    const MountConfig& m = c.mount;
    spec.mount = {m.x_m, m.y_m, m.z_m, m.roll_rad, m.pitch_rad, m.yaw_rad};
    return spec;
}

std::unique_ptr<Backend> MakeSimBackend(const RoverConfig& config,
                                        const SimBackendOptions& options) {
    hal::SimHalOptions hal_options;
    hal_options.imu_device = config.imu.device;
    hal_options.can_interface = config.motors.can_interface;
    // Rover names camera tasks only for the cameras its HAL has.
    hal_options.camera_count =
        options.render_cameras ? static_cast<int>(config.cameras.size()) : 0;
    auto backend = std::make_unique<Backend>();
    backend->sim = std::make_unique<hal::SimHal>(hal::MakeSimHal(hal_options));

    // The simulated rover is built like the configured one: same wheels,
    // gearing and CAN node ids (left wheels first), same sensor mounting.
    hal::sim::SimWorldOptions world;
    world.vehicle.wheel_radius_m = config.motors.wheel_radius_m;
    world.vehicle.track_width_m = config.motors.track_width_m;
    world.vehicle.max_speed_m_s = config.mission.max_speed_mps;
    world.gear_ratio = config.motors.gear_ratio;
    world.left_node_ids.clear();
    world.right_node_ids.clear();
    const std::size_t half = config.motors.node_ids.size() / 2;
    for (std::size_t i = 0; i < config.motors.node_ids.size(); ++i) {
        auto& side = i < half ? world.left_node_ids : world.right_node_ids;
        side.push_back(static_cast<std::uint8_t>(config.motors.node_ids[i]));
    }
    const MountConfig& lm = config.lidar.mount;
    world.lidar.mount = {lm.x_m, lm.y_m, lm.z_m, lm.roll_rad, lm.pitch_rad, lm.yaw_rad};
    world.lidar.rotation_rate_hz = config.lidar.rotation_rate_hz;
    const MountConfig& im = config.imu.mount;
    world.imu.mount = {im.x_m, im.y_m, im.z_m, im.roll_rad, im.pitch_rad, im.yaw_rad};
    world.imu.rate_hz = config.imu.rate_hz;
    backend->world = hal::sim::SimWorld::FromFile(WorldFilePath(config.sim.world),
                                                  static_cast<std::uint64_t>(config.sim.seed),
                                                  world, backend->sim->world);
    if (!options.render_cameras) return backend;

    std::vector<hal::sim::SimCameraSpec> cameras;
    for (const CameraSection& c : config.cameras) cameras.push_back(SimCameraSpecOf(c));
    hal::sim::WorldCameraOptions camera_options;
    // Sensor noise follows the run's seed, so a run stays a function of its seed.
    camera_options.render.noise_seed = static_cast<std::uint64_t>(config.sim.seed);
    hal::sim::SimWorld* sim_world = backend->world.get();
    std::shared_ptr<hal::sim::CameraScene> scene;
    camera_options.scene_out = &scene;
    const hal::Status s = hal::sim::RegisterWorldCameras(
        sim_world->world(), cameras,
        [sim_world](MonotonicTime t) { return sim_world->TruthAt(t).WorldFromBase(); },
        backend->sim->world.cameras.get(), camera_options);
    if (!s.ok()) {
        throw hal::sim::WorldConfigError("the configured cameras cannot be simulated: " +
                                         s.message());
    }
    // A sample the collector arm picks up leaves every camera's view.
    if (scene) {
        sim_world->SetCollectedSink(
            [scene](std::uint32_t object) { scene->SetObjectHidden(object, true); });
    }
    return backend;
}

}  // namespace forager::mission
