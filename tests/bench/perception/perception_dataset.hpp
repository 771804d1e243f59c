#pragma once
// The simulator's detection data set shared by the perception benchmarks
// (saliency/presence Table 3, the cascade). Generated once per build folder
// under <binary dir>/bench/perception-dataset with fixed options and reused
// while its options stamp matches; every benchmark that calls
// EnsurePerceptionDataset() gets the same images.
//
// Layout: see hal/sim/camera/dataset_export.hpp (environment/class/image_NNNN.png,
// labels.csv). 3 environments x (5 classes x 40 + 200 background) = 1200 images,
// about 80 s of CPU time to generate (one core) and ~630 MB on disk.

#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "hal/sim/camera/dataset_export.hpp"
#include "mission/config/config_schema.hpp"
#include "mission/config/rover_config.hpp"
#include "mission/hal_factory.hpp"

namespace forager::bench {

struct PerceptionDataset {
    bool ok = false;
    std::string error;             // why it could not be made (when !ok)
    std::filesystem::path folder;  // holds labels.csv and the environment folders
    bool generated = false;        // true when this call wrote it
};

// The camera of the perception benchmarks: config/rover.yaml camera_0.
inline mission::CameraSection PerceptionDatasetCamera() {
    mission::RoverConfig config;
    mission::ConfigSchema schema;
    mission::BindRoverConfig(&config, &schema);
    try {
        schema.ApplyFile(std::string(FORAGER_SOURCE_DIR) + "/config/rover.yaml");
    } catch (const std::exception&) {
        // The defaults in rover_config.hpp equal the shipped file (a unit test checks it).
    }
    return config.cameras[0];
}

// The export options every perception benchmark uses: images_per_class 40,
// background_images 200, seed 7, the camera of PerceptionDatasetCamera().
inline hal::sim::DatasetExportOptions PerceptionDatasetOptions() {
    hal::sim::DatasetExportOptions o;
    o.seed = 7;
    o.images_per_class = 40;
    o.background_images = 200;
    const mission::CameraSection c = PerceptionDatasetCamera();
    o.camera = mission::SimCameraSpecOf(c);
    o.exposure_s = c.exposure_s;
    o.gain_db = c.gain_db;
    return o;
}

// Everything the images depend on, one line of text: a folder whose stamp differs is remade.
inline std::string PerceptionDatasetStamp(const hal::sim::DatasetExportOptions& o) {
    std::ostringstream s;
    s.precision(17);
    s << "v3 seed=" << o.seed << " per_class=" << o.images_per_class
      << " background=" << o.background_images << " worlds=" << o.worlds_per_environment
      << " envs=" << o.environments.size() << " range=" << o.min_range_m << ".." << o.max_range_m
      << " cam=" << o.camera.width_px << "x" << o.camera.height_px
      << " f=" << o.camera.focal_length_px << " c=" << o.camera.principal_x_px << ","
      << o.camera.principal_y_px << " mount=" << o.camera.mount.x_m << "," << o.camera.mount.y_m
      << "," << o.camera.mount.z_m << "," << o.camera.mount.roll_rad << ","
      << o.camera.mount.pitch_rad << "," << o.camera.mount.yaw_rad << " exposure=" << o.exposure_s
      << "+-" << o.exposure_variation << " gain=" << o.gain_db << " pitch+-" << o.pitch_jitter_rad
      << " sun=" << o.sun_elevation_deg.min
      << ".." << o.sun_elevation_deg.max << " min_px=" << o.min_sample_pixels;
    return s.str();
}

// Makes the data set if it is missing or stale and returns its folder. Safe when several
// benchmark processes of one build call it at once (a lock file serialises them; the set is
// written to a scratch folder and renamed into place, so a reader never sees half of it).
inline PerceptionDataset EnsurePerceptionDataset() {
    namespace fs = std::filesystem;
    PerceptionDataset result;
    const fs::path bench = fs::path(FORAGER_BINARY_DIR) / "bench";
    result.folder = bench / "perception-dataset";
    hal::sim::DatasetExportOptions options = PerceptionDatasetOptions();
    const std::string stamp = PerceptionDatasetStamp(options);
    const fs::path stamp_file = result.folder / "options-stamp.txt";

    std::error_code ec;
    fs::create_directories(bench, ec);
    const fs::path lock_path = bench / "perception-dataset.lock";
    const int lock_fd = ::open(lock_path.c_str(), O_CREAT | O_RDWR, 0644);
    if (lock_fd < 0) {
        result.error = "cannot open lock file " + lock_path.string();
        return result;
    }
    ::flock(lock_fd, LOCK_EX);

    auto read_stamp = [&]() {
        std::ifstream in(stamp_file);
        std::string line;
        std::getline(in, line);
        return line;
    };
    if (fs::exists(result.folder / "labels.csv") && read_stamp() == stamp) {
        result.ok = true;
    } else {
        const fs::path scratch = bench / "perception-dataset.partial";
        fs::remove_all(scratch, ec);
        options.output_dir = scratch.string();
        const hal::Status status = hal::sim::ExportDataset(options);
        if (!status) {
            result.error = "ExportDataset: " + status.message();
        } else {
            std::ofstream(scratch / "options-stamp.txt") << stamp << "\n";
            fs::remove_all(result.folder, ec);
            fs::rename(scratch, result.folder, ec);
            if (ec) {
                result.error = "cannot move the data set into " + result.folder.string();
            } else {
                result.ok = true;
                result.generated = true;
            }
        }
    }
    ::flock(lock_fd, LOCK_UN);
    ::close(lock_fd);
    return result;
}

}  // namespace forager::bench
