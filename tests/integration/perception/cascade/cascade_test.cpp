// The full cascade on rendered frames: trained on a tiny simulated data set,
// it finds a new rendered sample at the right pixel (within 20 px) and class,
// with bearing and range from the camera model; and what it (and every
// saliency method) gives on the real photos of FORAGER_DATA_DIR/images.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "hal/sim/camera/dataset_export.hpp"
#include "mission/detector_models.hpp"
#include "mission/hal_factory.hpp"
#include "perception/cascade.hpp"

namespace {

using namespace forager;
namespace fs = std::filesystem;

// The front camera of the default configuration (rover_config.cpp, equal to config/rover.yaml).
const mission::CameraSection kCamera = mission::RoverConfig{}.cameras[0];

fs::path Export(const std::string& name, std::uint64_t seed, int per_class, int background) {
    const fs::path dir = fs::temp_directory_path() / ("forager-cascade-" + name);
    fs::remove_all(dir);
    hal::sim::DatasetExportOptions o;
    o.output_dir = dir.string();
    o.seed = seed;
    o.environments = {hal::sim::Environment::kGreenGrass};
    o.images_per_class = per_class;
    o.background_images = background;
    o.worlds_per_environment = 1;
    o.max_range_m = 5.0;
    o.camera = mission::SimCameraSpecOf(kCamera);
    const auto status = hal::sim::ExportDataset(o);
    EXPECT_TRUE(status) << status.message();
    return dir;
}

// The exported images' camera, at the pitch of each view.
drivers::camera::CameraModel CameraOf(const mission::LabelledImage& image) {
    return mission::CameraModelOfImage(kCamera, image);
}

std::optional<perception::DetectorModels> TrainOn(const fs::path& dir) {
    std::string error;
    const auto dataset = mission::ReadLabelledDataset(dir, &error);
    EXPECT_TRUE(dataset) << error;
    if (!dataset) return std::nullopt;
    perception::DetectorTrainer trainer;
    for (const auto& image : dataset->images) {
        EXPECT_TRUE(image.camera_pitch_rad) << image.file << " has no pitch in views.csv";
        trainer.AddImage(cv::imread((dir / image.file).string(), cv::IMREAD_COLOR), image.objects,
                         CameraOf(image));
    }
    perception::DetectorTrainingReport report;
    auto models = trainer.Train(&error, &report);
    EXPECT_TRUE(models) << error;
    std::printf("trained on %d images: %d blobs, %d SVs, %d samples missed by localization\n",
                report.images, report.classifier.samples, report.classifier.support_vectors,
                report.missed_objects);
    return models;
}

TEST(Cascade, GivenATinyTrainingSetWhenANewRenderedSampleIsSeenThenItIsFoundAtTheRightPixelAndClass) {
    const fs::path train_dir = Export("train", 11, 6, 12);
    auto models = TrainOn(train_dir);
    ASSERT_TRUE(models);
    const fs::path test_dir = Export("test", 12, 2, 2);
    std::string error;
    const auto test = mission::ReadLabelledDataset(test_dir, &error);
    ASSERT_TRUE(test) << error;

    perception::DetectionCascade cascade({}, models->classifier, models->presence);
    int found = 0, objects = 0, background_detections = 0;
    std::vector<perception::Detection> detections;
    for (const auto& image : test->images) {
        const cv::Mat bgr = cv::imread((test_dir / image.file).string(), cv::IMREAD_COLOR);
        const drivers::camera::CameraModel camera = CameraOf(image);
        cascade.Detect(bgr, 1, camera, &detections);
        if (image.objects.empty()) {
            background_detections += static_cast<int>(detections.size());
            continue;
        }
        for (const auto& o : image.objects) {
            ++objects;
            for (const auto& d : detections) {
                if (d.detection_class != o.label) continue;
                if (std::hypot(d.centre_px.x() - o.centre_x_px, d.centre_px.y() - o.centre_y_px) > 20.0) {
                    continue;
                }
                ++found;
                EXPECT_EQ(d.camera_index, 1);
                EXPECT_GT(d.probability, 0.5);
                // Bearing and range from the camera model at the detection's centre.
                const auto hit = camera.GroundIntersection(d.centre_px);
                ASSERT_TRUE(hit);
                EXPECT_NEAR(d.range_m, hit->range_m, 1e-9);
                EXPECT_NEAR(d.bearing_rad, *camera.BearingRad(d.centre_px), 1e-9);  // the ray's bearing
                EXPECT_GT(d.range_m, 0.5);
                EXPECT_LT(d.range_m, 12.0);
                break;
            }
        }
    }
    std::printf("found %d of %d rendered samples; %d detections on background images\n", found,
                objects, background_detections);
    // Trained on 42 images of one world: about half the samples are found (the data set's
    // small, far samples are often not the most salient spot of their frame).
    EXPECT_GE(found, objects / 3);
    EXPECT_EQ(background_detections, 0);
    fs::remove_all(train_dir);
    fs::remove_all(test_dir);
}

TEST(Cascade, GivenTheRealPhotosWhenTheShippedModelsRunThenTheyReportWhatTheySee) {
    const fs::path images = fs::path(FORAGER_DATA_DIR) / "images";
    if (!fs::is_directory(images)) GTEST_SKIP() << "no real images in " << images;
    std::string error;
    auto models = mission::LoadDetectorModels(fs::path(FORAGER_SOURCE_DIR) / "config/models", &error);
    ASSERT_TRUE(models) << error;
    perception::DetectionCascade cascade({}, models->classifier, models->presence);
    const drivers::camera::CameraModel camera;
    int seen = 0;
    for (const auto& entry : fs::directory_iterator(images)) {
        const cv::Mat original = cv::imread(entry.path().string(), cv::IMREAD_COLOR);
        if (original.empty()) continue;
        ++seen;
        cv::Mat frame;
        cv::resize(original, frame, cv::Size(640, 480), 0, 0, cv::INTER_AREA);
        for (auto method : perception::kAllSaliencyMethods) {
            const cv::Mat s = perception::ComputeSaliency(frame, method);
            ASSERT_EQ(s.size(), frame.size());
            cv::Point peak;
            double max_v = 0.0;
            cv::minMaxLoc(s, nullptr, &max_v, nullptr, &peak);
            std::printf("%s %s: saliency peak at (%d, %d), mean %.1f\n",
                        entry.path().filename().c_str(), perception::ToString(method), peak.x,
                        peak.y, cv::mean(s)[0]);
        }
        perception::CascadeTrace trace;
        std::vector<perception::Detection> detections;
        cascade.set_use_presence(false);
        cascade.Detect(frame, 0, camera, &detections, &trace);
        std::printf("%s: presence posterior %.2f; %zu candidates, %zu detections (no PD)\n",
                    entry.path().filename().c_str(),
                    models->presence.Predict([&] {
                        cv::Mat h;
                        perception::SaliencyHistogram(cascade.ComputeSaliency(frame), h);
                        return h;
                    }()).posterior,
                    trace.candidates.size(), detections.size());
        for (std::size_t i = 0; i < trace.candidates.size(); ++i) {
            const auto& c = trace.candidates[i];
            std::printf("  candidate (%.0f, %.0f) %dx%d px: %s p=%.2f\n", c.centre_x_px,
                        c.centre_y_px, c.box.width(), c.box.height(),
                        perception::ToString(trace.probabilities[i].best),
                        trace.probabilities[i].best_probability);
        }
        for (const auto& d : detections) {
            EXPECT_GE(d.probability, 0.5);
            EXPECT_NE(d.detection_class, perception::DetectionClass::kBackground);
        }
    }
    EXPECT_GT(seen, 0);
}

}  // namespace
