#pragma once
// The detection cascade's model files (a models folder) and its labelled
// image folders, for the rover's start-up, `forager detect` and
// `forager train-detector`.
//
// Models folder layout (config/models/ holds the shipped defaults):
//   presence.yaml     perception::PresenceDetector::Serialize text
//   classifier.yaml   perception::SampleClassifier::Serialise text
// A missing, unreadable, oversized or malformed file is an error that names
// the file and the reason; the rover refuses to start on it.
//
// Labelled image folder: hal/sim/camera/dataset_export.hpp's layout
// (labels.csv with file,environment,class,x_min,y_min,x_max,y_max,centre_x,
// centre_y and the images it names; optionally views.csv with file,
// camera_pitch_rad), from the simulator or real images laid out the same way.

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "mission/config/rover_config.hpp"
#include "perception/cascade.hpp"

namespace forager::mission {

// The pinhole model of a configured camera (no distortion in the configuration).
drivers::camera::CameraModel CameraModelFromConfig(const CameraSection& camera);
// The rover's cascade settings from the configuration: candidates are kept
// from half the approach probability (re-detections while approaching), rays
// reach three times the trusted range, presence detection as configured.
perception::CascadeParams CascadeParamsFromConfig(const PerceptionSection& perception);

// config/models (checkout), <source>/config/models, /etc/forager/models: the first that exists.
std::filesystem::path DefaultModelsDir();

std::optional<perception::DetectorModels> LoadDetectorModels(const std::filesystem::path& dir,
                                                             std::string* error);
// Writes both files (creating the folder); false with the reason on failure.
bool SaveDetectorModels(const perception::DetectorModels& models, const std::filesystem::path& dir,
                        std::string* error);

struct LabelledImage {
    std::string file;         // relative to the data set folder
    std::string environment;  // green_grass | sand | patchy_brown_grass | ...
    perception::DetectionClass folder_class = perception::DetectionClass::kBackground;
    std::vector<perception::LabelledObject> objects;  // empty for a background image
    // The camera's pitch for this image when the data set says (views.csv:
    // file,camera_pitch_rad; the simulator's export pitches each view), else
    // the configured mount's.
    std::optional<double> camera_pitch_rad;
};

struct LabelledDataset {
    std::filesystem::path folder;
    std::vector<LabelledImage> images;  // in labels.csv order of first appearance
    int skipped_rows = 0;               // malformed rows, not used
    int skipped_view_rows = 0;          // malformed or unknown-file views.csv rows
};

// Reads <folder>/labels.csv and, when present, <folder>/views.csv. Fails
// (nullopt, reason) when labels.csv is missing or has no valid row; malformed
// rows of either are counted and skipped.
std::optional<LabelledDataset> ReadLabelledDataset(const std::filesystem::path& folder,
                                                   std::string* error);

// The camera an image of a data set was taken with: the configured camera,
// pitched as the image's view says when it says.
drivers::camera::CameraModel CameraModelOfImage(const CameraSection& camera,
                                                const LabelledImage& image);

}  // namespace forager::mission
