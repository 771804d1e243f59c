#include "perception/cascade.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace forager::perception {

namespace {

// A pixel of a frame_size frame in the camera model's own image size.
Eigen::Vector2d ToModelPixel(const drivers::camera::Intrinsics& in, const cv::Size& frame_size,
                             const Eigen::Vector2d& pixel) {
    Eigen::Vector2d p = pixel;
    if (frame_size.width > 0 && frame_size.height > 0 &&
        (frame_size.width != in.width_px || frame_size.height != in.height_px)) {
        // Pixel centres at integers: scale the pixel edges, not the centres.
        p.x() = (pixel.x() + 0.5) * in.width_px / frame_size.width - 0.5;
        p.y() = (pixel.y() + 0.5) * in.height_px / frame_size.height - 0.5;
    }
    return p;
}

// The ground sample distance at a pixel whose ray met the ground at `hit` (or missed it).
double MetresPerPixelAt(const drivers::camera::Intrinsics& in, const cv::Size& frame_size,
                        const std::optional<drivers::camera::GroundHit>& hit,
                        double max_ground_distance_m) {
    const double distance_m = hit ? hit->distance_m : max_ground_distance_m;
    // A frame pixel spans width_px / frame width model pixels.
    const double scale = frame_size.width > 0 ? static_cast<double>(in.width_px) / frame_size.width
                                              : 1.0;
    return distance_m * scale / std::max(in.fx_px, 1e-9);
}

void LocateAt(const drivers::camera::CameraModel& camera, const Eigen::Vector2d& model_pixel,
              const std::optional<drivers::camera::GroundHit>& hit, Detection* detection) {
    detection->bearing_rad =
        camera.BearingRad(model_pixel).value_or(std::numeric_limits<double>::quiet_NaN());
    if (hit) {
        detection->range_m = hit->range_m;
        detection->ground_point_base_m = hit->point_m;
    } else {
        detection->range_m = std::numeric_limits<double>::quiet_NaN();
        detection->ground_point_base_m.reset();
    }
}

}  // namespace

double MetresPerPixel(const drivers::camera::CameraModel& camera, const cv::Size& frame_size,
                      const Eigen::Vector2d& pixel, double ground_z_m,
                      double max_ground_distance_m) {
    const Eigen::Vector2d p = ToModelPixel(camera.intrinsics(), frame_size, pixel);
    return MetresPerPixelAt(camera.intrinsics(), frame_size,
                            camera.GroundIntersection(p, ground_z_m, max_ground_distance_m),
                            max_ground_distance_m);
}

void Locate(const drivers::camera::CameraModel& camera, const cv::Size& frame_size,
            const Eigen::Vector2d& pixel, double ground_z_m, double max_ground_distance_m,
            Detection* detection) {
    const Eigen::Vector2d p = ToModelPixel(camera.intrinsics(), frame_size, pixel);
    LocateAt(camera, p, camera.GroundIntersection(p, ground_z_m, max_ground_distance_m), detection);
}

DetectionCascade::DetectionCascade(const CascadeParams& params, SampleClassifier classifier,
                                   std::optional<PresenceDetector> presence)
    : params_(params),
      classifier_(std::move(classifier)),
      presence_(std::move(presence)),
      saliency_computer_(params.saliency_method, params.saliency),
      localizer_(params.localization) {}

const cv::Mat& DetectionCascade::ComputeSaliency(const cv::Mat& bgr) {
    saliency_computer_.Compute(bgr, saliency_);
    return saliency_;
}

PresenceResult DetectionCascade::Presence(const cv::Mat& saliency) {
    if (!presence_) return PresenceResult{true, 0.0, 0.5};
    return presence_->PredictMap(saliency);
}

void DetectionCascade::Localize(const cv::Mat& bgr, const cv::Mat& saliency,
                                std::vector<BlobCandidate>* out) {
    localizer_.Localize(bgr, saliency, out);
}

ClassProbabilities DetectionCascade::Classify(const BlobCandidate& candidate) {
    ComputeFeatures(candidate, classifier_.feature_params(), &features_);
    return classifier_.Classify(features_);
}

void DetectionCascade::Detect(const cv::Mat& bgr, int camera_index,
                              const drivers::camera::CameraModel& camera,
                              std::vector<Detection>* detections, CascadeTrace* trace) {
    detections->clear();
    CascadeTrace& t = trace ? *trace : scratch_trace_;
    t.presence_ran = false;
    t.presence = PresenceResult{};
    t.candidates.clear();
    t.probabilities.clear();
    if (bgr.empty() || bgr.type() != CV_8UC3) return;

    ComputeSaliency(bgr);
    if (saliency_.empty()) return;
    if (params_.use_presence && presence_) {
        t.presence_ran = true;
        t.presence = presence_->PredictMap(saliency_);
        if (!t.presence.present) return;  // a background frame ends here
    }
    localizer_.Localize(bgr, saliency_, &t.candidates);
    for (auto& candidate : t.candidates) {
        // One ground ray per blob centre: its scale for the features, its place if confident.
        const Eigen::Vector2d centre_px{candidate.centre_x_px, candidate.centre_y_px};
        const Eigen::Vector2d model_px = ToModelPixel(camera.intrinsics(), bgr.size(), centre_px);
        const auto hit =
            camera.GroundIntersection(model_px, params_.ground_z_m, params_.max_ground_distance_m);
        candidate.metres_per_px =
            MetresPerPixelAt(camera.intrinsics(), bgr.size(), hit, params_.max_ground_distance_m);
        const ClassProbabilities p = Classify(candidate);
        t.probabilities.push_back(p);
        if (p.best == DetectionClass::kBackground || p.best_probability < params_.min_probability) {
            continue;
        }
        Detection d;
        d.camera_index = camera_index;
        d.detection_class = p.best;
        d.probability = p.best_probability;
        d.box = candidate.box;
        d.centre_px = centre_px;
        LocateAt(camera, model_px, hit, &d);
        detections->push_back(d);
    }
    std::stable_sort(detections->begin(), detections->end(),
                     [](const Detection& a, const Detection& b) { return a.probability > b.probability; });
}

std::optional<DetectionClass> CandidateLabel(const BlobCandidate& candidate,
                                             const std::vector<LabelledObject>& objects,
                                             double match_radius_px) {
    const double r2 = match_radius_px * match_radius_px;
    double best_d2 = r2;
    std::optional<DetectionClass> matched;
    bool overlaps = false;
    for (const auto& o : objects) {
        const double dx = candidate.centre_x_px - o.centre_x_px;
        const double dy = candidate.centre_y_px - o.centre_y_px;
        const double d2 = dx * dx + dy * dy;
        if (d2 <= best_d2) {
            best_d2 = d2;
            matched = o.label;
        }
        if (candidate.box.x_min <= o.box.x_max && o.box.x_min <= candidate.box.x_max &&
            candidate.box.y_min <= o.box.y_max && o.box.y_min <= candidate.box.y_max) {
            overlaps = true;
        }
    }
    if (matched) return matched;
    if (overlaps) return std::nullopt;
    return DetectionClass::kBackground;
}

DetectorTrainer::DetectorTrainer(const DetectorTrainingParams& params)
    : params_(params),
      saliency_computer_(params.cascade.saliency_method, params.cascade.saliency),
      localizer_(params.cascade.localization) {}

void DetectorTrainer::AddImage(const cv::Mat& bgr, const std::vector<LabelledObject>& objects,
                               const drivers::camera::CameraModel& camera) {
    if (bgr.empty() || bgr.type() != CV_8UC3) return;
    saliency_computer_.Compute(bgr, saliency_);
    if (saliency_.empty()) return;
    ++images_;
    ++report_.images;
    if (!objects.empty()) ++report_.object_images;
    SaliencyHistogram(saliency_, histogram_);
    presence_features_.push_back(histogram_);
    presence_labels_.push_back(!objects.empty());

    localizer_.Localize(bgr, saliency_, &candidates_);
    std::vector<bool> found(objects.size(), false);
    for (auto& c : candidates_) {
        c.metres_per_px = MetresPerPixel(camera, bgr.size(), {c.centre_x_px, c.centre_y_px},
                                         params_.cascade.ground_z_m,
                                         params_.cascade.max_ground_distance_m);
        ++report_.candidates;
        const auto label = CandidateLabel(c, objects);
        if (!label) {
            ++report_.ignored_candidates;
            continue;
        }
        if (*label != DetectionClass::kBackground) {
            ++report_.matched_candidates;
            for (std::size_t i = 0; i < objects.size(); ++i) {
                const double dx = c.centre_x_px - objects[i].centre_x_px;
                const double dy = c.centre_y_px - objects[i].centre_y_px;
                if (dx * dx + dy * dy <= 400.0) found[i] = true;
            }
        }
        TrainingSample s;
        ComputeFeatures(c, params_.classifier.features, &s.features);
        s.label = *label;
        samples_.push_back(std::move(s));
    }
    for (bool f : found) report_.missed_objects += f ? 0 : 1;
}

std::optional<DetectorModels> DetectorTrainer::Train(std::string* error,
                                                     DetectorTrainingReport* report) {
    std::string scratch_error;
    if (!error) error = &scratch_error;
    PresenceDetector presence(params_.presence);
    std::string presence_error;
    if (!presence.Train(presence_features_, presence_labels_, &presence_error)) {
        *error = "presence detection: " + presence_error;
        return std::nullopt;
    }
    std::string classifier_error;
    auto classifier = SampleClassifier::Train(samples_, params_.classifier, &classifier_error,
                                              &report_.classifier);
    if (!classifier) {
        *error = "classifier: " + classifier_error;
        return std::nullopt;
    }
    report_.presence_components = presence.components();
    if (report) *report = report_;
    return DetectorModels{std::move(presence), std::move(*classifier)};
}

}  // namespace forager::perception
