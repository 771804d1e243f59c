#pragma once
// Labelled camera images from simulated worlds, built the way the paper's
// detection data set is (section 3.3, Figure 11): three environments (green
// grass, sand, patchy brown grass), the five sample classes of Table 1 and
// background-only images. For training and testing the detection cascade
// (leave-one-environment-out), not rover code: it writes files.
//
// Layout under output_dir:
//   <environment>/<class>/image_NNNN.png   RGB, width x height of the camera
//   labels.csv                             one row per labelled sample, or
//                                          one row per background image
//   views.csv                              file,camera_pitch_rad: the pitch
//                                          the camera was turned to for
//                                          each image (the view's camera
//                                          model: ranges, sizes in metres)
// environment: green_grass | sand | patchy_brown_grass; class: hook | ball |
// tube | stone | wood | background. labels.csv columns:
//   file,environment,class,x_min,y_min,x_max,y_max,centre_x,centre_y
// with `file` relative to output_dir, the box inclusive in pixels over the
// sample's visible pixels and the centre their centroid; -1 in every box
// column for background. An image in a class folder shows a sample of that
// class (at least min_sample_pixels visible) and no sample of another class
// (several of its own class get a row each); a background image shows no
// sample. Confusers (flowers, glare, dry grass, sand patches) appear in both
// and are not labelled.
//
// Views are the rover's: the camera at its mount pitch within
// pitch_jitter_rad (terrain, body pitch), as the paper's data set was taken
// from its rover. A sample view stands the rover level at a random pose
// 1-8 m (min_range_m, max_range_m) from a sample, turned so that it lands in
// the middle 70 % of the columns; the range must put it on a row of the
// frame, so far ones need the camera pitched up. Background views are random
// poses. (Sample views once pitched the camera to put the sample on a random
// row, often with the horizon in view, while background views never had it:
// presence detection learnt the horizon, and rejected 18 % of the sample
// images taken at the rover's own pitch against 1-3 % of the others.) Several worlds per
// environment (layout, sun position) and a random exposure per image vary the
// illumination. Everything follows from `seed`: the same options write the
// same files, byte for byte.

#include <cstdint>
#include <string>
#include <vector>

#include "hal/sim/camera/camera_renderer.hpp"
#include "hal/sim/world/world_config.hpp"
#include "hal/status.hpp"

namespace forager::hal::sim {

struct DatasetExportOptions {
    std::string output_dir;
    std::uint64_t seed = 1;
    std::vector<Environment> environments{Environment::kGreenGrass, Environment::kSand,
                                          Environment::kPatchyBrownGrass};
    int images_per_class = 20;        // per environment and sample class
    int background_images = 40;       // per environment
    int worlds_per_environment = 2;   // images are spread over this many worlds
    double min_range_m = 1.0;         // camera to sample, horizontal
    double max_range_m = 8.0;
    SimCameraSpec camera;             // intrinsics and mount position; pitch chosen per view
    double exposure_s = 0.003;        // mean exposure; each image x [1 - v, 1 + v]
    double exposure_variation = 0.3;
    double gain_db = 0.0;
    Range sun_elevation_deg{25.0, 70.0};
    double pitch_jitter_rad = 0.15;   // camera pitch: the mount's within this
    int min_sample_pixels = 6;
    int max_attempts_per_image = 60;  // random views tried before giving up on an image
};

struct DatasetExportSummary {
    int images = 0;            // PNG files written
    int labelled_samples = 0;  // labels.csv rows other than background
    int rejected_views = 0;    // random views that showed the wrong thing
};

// Writes the data set. Fails with the reason (a folder or file that cannot be
// written, a world that cannot be generated, an image for which no view was
// found in max_attempts_per_image tries); files written before stay.
Status ExportDataset(const DatasetExportOptions& options, DatasetExportSummary* summary = nullptr);

// "hook", ..., "wood"; the folder names of the classes.
const char* DatasetClassName(SampleClass c);

}  // namespace forager::hal::sim
