#pragma once
// The three-stage sample-detection cascade (the paper's section 3, Figure 7):
// saliency -> presence detection (3.2.1) -> localization (3.2.2) ->
// classification (3.2.3) -> Detection with bearing and ground range from the
// camera model.
//
//   DetectionCascade cascade(params, classifier, presence);   // at start-up
//   cascade.Detect(bgr, camera_index, camera_model, &detections);  // per frame
//
// Input: a BGR frame (CV_8UC3), normally at the camera's resolution; a frame of
// another size is processed as it is and its pixels are scaled to the camera
// model's intrinsics for bearing and range. Pure computation: no I/O, no
// clock. A cascade keeps per-frame buffers: not thread-safe, one per camera
// task (a copy of the models each).
//
// The training side (DetectorTrainer) runs the same saliency and localization
// on labelled images and trains the presence detector and the classifier
// from what they give, so the classifier learns exactly the candidates the
// cascade will show it; background candidates come from every image, also
// the ones presence detection would reject (the paper's 8x background, 3.3.3).

#include <optional>
#include <vector>

#include <opencv2/core.hpp>

#include "drivers/camera/camera_model.hpp"
#include "perception/classification/sample_classifier.hpp"
#include "perception/detection.hpp"
#include "perception/localization/localization.hpp"
#include "perception/presence/presence_detector.hpp"
#include "perception/saliency/saliency.hpp"

namespace forager::perception {

struct CascadeParams {
    // The paper picks FT by Table 3; on our frames (small samples, sky, large
    // ground patches) FT's global mean makes the patches salient and the
    // samples not, and FTL (FT against the local surround) gives the best
    // presence F1 and cascade F1 of the methods at about FT's cost
    // (bench-perception.json), so it is the default.
    SaliencyMethod saliency_method = SaliencyMethod::kFtl;
    SaliencyParams saliency;
    bool use_presence = true;  // false: every frame goes to localization ('No PD')
    LocalizationParams localization;
    // A candidate whose most probable class is a sample class is reported
    // when that probability reaches this.
    double min_probability = 0.5;
    double ground_z_m = 0.0;                // flat ground, base frame
    double max_ground_distance_m = 200.0;   // along the ray; farther is "no range"
};

// What the stages did with the last frame (benchmarks, overlays, logs).
struct CascadeTrace {
    bool presence_ran = false;
    PresenceResult presence;
    std::vector<BlobCandidate> candidates;          // localization's output
    std::vector<ClassProbabilities> probabilities;  // one per candidate
};

class DetectionCascade {
  public:
    // presence: required when params.use_presence (without one, every frame
    // goes on to localization as with use_presence false).
    DetectionCascade(const CascadeParams& params, SampleClassifier classifier,
                     std::optional<PresenceDetector> presence);

    const CascadeParams& params() const { return params_; }
    void set_use_presence(bool use) { params_.use_presence = use; }

    // Detections of one frame, most probable first; `detections` is cleared
    // first. An empty or non-CV_8UC3 frame gives none.
    void Detect(const cv::Mat& bgr, int camera_index, const drivers::camera::CameraModel& camera,
                std::vector<Detection>* detections, CascadeTrace* trace = nullptr);

    // The stages on their own, for benchmarks and training (same buffers).
    const cv::Mat& ComputeSaliency(const cv::Mat& bgr);  // the map, valid until the next call
    PresenceResult Presence(const cv::Mat& saliency);
    void Localize(const cv::Mat& bgr, const cv::Mat& saliency, std::vector<BlobCandidate>* out);
    ClassProbabilities Classify(const BlobCandidate& candidate);

  private:
    CascadeParams params_;
    SampleClassifier classifier_;
    std::optional<PresenceDetector> presence_;
    SaliencyComputer saliency_computer_;
    Localizer localizer_;
    cv::Mat saliency_;
    std::vector<float> features_;
    CascadeTrace scratch_trace_;
};

// Bearing and ground range of a pixel (in a frame of frame_size) through the camera model.
void Locate(const drivers::camera::CameraModel& camera, const cv::Size& frame_size,
            const Eigen::Vector2d& pixel, double ground_z_m, double max_ground_distance_m,
            Detection* detection);

// Metres per pixel at `pixel` (in a frame of frame_size): the distance along
// its ray to the plane z = ground_z_m over the focal length, so that a blob's
// size in pixels times it is its size in metres. A ray that misses the ground
// within max_ground_distance_m (at or above the horizon) counts at that distance.
double MetresPerPixel(const drivers::camera::CameraModel& camera, const cv::Size& frame_size,
                      const Eigen::Vector2d& pixel, double ground_z_m,
                      double max_ground_distance_m);

// A labelled sample in a training image (the data set's labels.csv row).
struct LabelledObject {
    DetectionClass label = DetectionClass::kHook;
    BoxPx box;
    double centre_x_px = 0.0;
    double centre_y_px = 0.0;
};

// The label a localization candidate trains with: the class of the labelled
// object whose centre lies within match_radius_px of the candidate's centre;
// background when its box touches no labelled object; nullopt (do not train
// on it) when it overlaps an object without matching its centre, a piece of
// an object or its shadow that is neither.
std::optional<DetectionClass> CandidateLabel(const BlobCandidate& candidate,
                                             const std::vector<LabelledObject>& objects,
                                             double match_radius_px = 20.0);

struct DetectorTrainingParams {
    CascadeParams cascade;  // saliency method and localization as the rover will run them
    PresenceParams presence;
    ClassifierParams classifier;
};

struct DetectorTrainingReport {
    int images = 0;
    int object_images = 0;
    int candidates = 0;               // localization candidates over all images
    int matched_candidates = 0;       // that matched a labelled object
    int ignored_candidates = 0;       // overlapping an object without matching it
    int missed_objects = 0;           // labelled objects no candidate matched
    int presence_components = 0;      // d
    ClassifierTrainingReport classifier;
};

struct DetectorModels {
    PresenceDetector presence;
    SampleClassifier classifier;
};

// Collects saliency histograms and candidate features image by image, then trains.
class DetectorTrainer {
  public:
    explicit DetectorTrainer(const DetectorTrainingParams& params = {});

    // One labelled image (BGR); `objects` empty for a background image;
    // `camera` the one it was taken with (the classifier's sizes in metres).
    void AddImage(const cv::Mat& bgr, const std::vector<LabelledObject>& objects,
                  const drivers::camera::CameraModel& camera);

    // Trains both models; nullopt with the reason in *error when either cannot be trained.
    std::optional<DetectorModels> Train(std::string* error, DetectorTrainingReport* report = nullptr);

    const std::vector<TrainingSample>& samples() const { return samples_; }
    int images() const { return images_; }

  private:
    DetectorTrainingParams params_;
    SaliencyComputer saliency_computer_;
    Localizer localizer_;
    cv::Mat saliency_;
    cv::Mat histogram_;
    cv::Mat presence_features_;
    std::vector<bool> presence_labels_;
    std::vector<TrainingSample> samples_;
    std::vector<BlobCandidate> candidates_;
    DetectorTrainingReport report_;
    int images_ = 0;
};

}  // namespace forager::perception
