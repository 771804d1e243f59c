#pragma once
// Builds the HAL for the backend the configuration names. mission/ is the one
// place that knows every backend; module code only sees hal/*.hpp interfaces.

#include <memory>

#include "hal/hal.hpp"
#include "hal/sim/camera/camera_renderer.hpp"
#include "hal/sim/sim_hal.hpp"
#include "hal/sim/world/sim_world.hpp"
#include "mission/config/rover_config.hpp"

namespace forager::mission {

// One backend's devices. For sim, `sim` also holds the world's end of every
// device; it outlives the Hal inside it (SimHal's member order).
struct Backend {
    Backend() = default;
    // Stops the simulated cameras first: a frame they render ahead reads the world.
    ~Backend();
    Backend(const Backend&) = delete;
    Backend& operator=(const Backend&) = delete;

    std::unique_ptr<hal::Hal> linux_hal;
    std::unique_ptr<hal::SimHal> sim;
    std::unique_ptr<hal::sim::SimWorld> world;  // destroyed first: it listens to sim's clock
    hal::Hal& hal() { return sim ? sim->hal : *linux_hal; }
};

// config/worlds/<name>.yaml: the source tree's, or the installed one.
std::string WorldFilePath(const std::string& name);

// The simulated camera of a configured one: same device name, intrinsics and mount.
hal::sim::SimCameraSpec SimCameraSpecOf(const CameraSection& camera);

// The real devices: UDP sockets, termios serial, SocketCAN, cameras by device
// string ("/dev/videoN" -> V4L2, anything else -> an Aravis camera id), the
// monotonic clock and one real-time thread per rate group.
struct LinuxBackendOptions {
    // false: no camera devices (the rover then names no camera tasks), for
    // benches that bring up the other devices first.
    bool cameras = true;
};
std::unique_ptr<Backend> MakeLinuxBackend(const RoverConfig& config,
                                          const LinuxBackendOptions& options = {});

struct SimBackendOptions {
    // Render the configured cameras' images. Rendering costs about 21 ms of CPU
    // per frame and camera (3 cameras at 15 Hz: about 1 s of CPU per simulated
    // second), so runs that need no images (most tests) turn it off; the rover
    // then has no cameras and names no camera tasks.
    bool render_cameras = true;
};

// In-process devices on virtual time, named as the configuration names them,
// and the simulated world of sim.world / sim.seed behind them; with
// options.render_cameras one sim camera per configured camera (device name,
// intrinsics and mount from cameras.*; rate, format, exposure and gain as the
// rover configures the camera), showing the world from the rover's ground-truth
// pose at each frame's exposure start. Throws hal::sim::WorldConfigError
// naming the file and key of a bad world file, or naming the camera that
// cannot be simulated (an empty or repeated device name, bad geometry).
std::unique_ptr<Backend> MakeSimBackend(const RoverConfig& config,
                                        const SimBackendOptions& options = {});

}  // namespace forager::mission
