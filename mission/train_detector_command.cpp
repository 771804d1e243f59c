#include "mission/train_detector_command.hpp"

#include <algorithm>
#include <cstdio>
#include <filesystem>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "mission/args.hpp"
#include "mission/cli.hpp"
#include "mission/config/config_schema.hpp"
#include "mission/config/rover_config.hpp"
#include "mission/detector_models.hpp"

namespace forager::mission {

std::string TrainDetectorHelp() {
    return "arguments:\n"
           "  DATASET_DIR                labelled images: labels.csv (file,environment,class,\n"
           "                             x_min,y_min,x_max,y_max,centre_x,centre_y) and the images\n"
           "options:\n"
           "  -o, --out DIR              where presence.yaml and classifier.yaml are written\n"
           "  --exclude-environment ENV  leave this environment's images out (repeatable)\n"
           "  --width-px W --height-px H camera resolution images are scaled to (default 640x480)\n"
           "  --config FILE              camera model (cameras.camera_0) the images were taken\n"
           "                             with (default: config/rover.yaml); the pitch of each\n"
           "                             image from DATASET_DIR/views.csv when it is there\n"
           "  --set KEY=VALUE            override one configuration value (repeatable)\n"
           "  --shape-weight W           the classifier's shape features against its colour\n"
           "                             histograms in the kernel (default 0.3)\n"
           "  --background-weight W      the SVM cost of a background sample against a\n"
           "                             sample class's (default 1)\n";
}

int TrainDetectorCommand(const std::vector<std::string>& argv_in) {
    std::vector<std::string> argv = argv_in;
    for (auto& a : argv) {
        if (a == "-o") a = "--out";
    }
    std::filesystem::path dataset_dir, out_dir;
    std::vector<std::string> excluded;
    cv::Size size(640, 480);
    perception::DetectorTrainingParams training;
    RoverConfig config;
    ConfigSchema schema;
    BindRoverConfig(&config, &schema);
    try {
        const Args args(argv, {},
                        {"out", "exclude-environment", "width-px", "height-px", "config", "set",
                         "shape-weight", "background-weight"});
        if (args.positional().size() != 1) throw UsageError("give exactly one DATASET_DIR");
        dataset_dir = args.positional().front();
        if (!args.Value("out")) throw UsageError("no output folder given (-o DIR)");
        out_dir = *args.Value("out");
        excluded = args.Values("exclude-environment");
        size.width = static_cast<int>(args.Integer("width-px", 16, 8192).value_or(640));
        size.height = static_cast<int>(args.Integer("height-px", 16, 8192).value_or(480));
        training.classifier.shape_weight =
            args.Number("shape-weight", 0.0, 100.0).value_or(training.classifier.shape_weight);
        training.classifier.background_weight =
            args.Number("background-weight", 0.01, 100.0)
                .value_or(training.classifier.background_weight);
        const std::string config_path = args.Value("config").value_or(FindRoverConfigFile());
        if (!config_path.empty()) schema.ApplyFile(config_path);
        schema.ApplyOverrides(args.Values("set"));
    } catch (const UsageError& e) {
        std::fprintf(stderr,
                     "forager train-detector: %s\n\nusage: forager train-detector DATASET_DIR -o "
                     "DIR\n%s",
                     e.what(), TrainDetectorHelp().c_str());
        return kExitUsage;
    } catch (const ConfigError& e) {
        std::fprintf(stderr, "forager train-detector: configuration error:\n%s\n", e.what());
        return kExitUsage;
    }
    const CameraSection& camera_config = config.cameras[0];
    if (!CameraModelFromConfig(camera_config).Valid()) {
        std::fprintf(stderr, "forager train-detector: camera_0 has an invalid camera model\n");
        return kExitUsage;
    }
    std::string error;
    const auto dataset = ReadLabelledDataset(dataset_dir, &error);
    if (!dataset) {
        std::fprintf(stderr, "forager train-detector: %s\n", error.c_str());
        return kExitFailure;
    }
    perception::DetectorTrainer trainer(training);
    int unreadable = 0, used = 0;
    for (const auto& image : dataset->images) {
        if (std::find(excluded.begin(), excluded.end(), image.environment) != excluded.end()) {
            continue;
        }
        cv::Mat bgr = cv::imread((dataset->folder / image.file).string(), cv::IMREAD_COLOR);
        if (bgr.empty()) {
            ++unreadable;
            continue;
        }
        std::vector<perception::LabelledObject> objects = image.objects;
        if (bgr.size() != size) {
            // Labels scale with the image (pixel edges, centres at integers).
            const double sx = static_cast<double>(size.width) / bgr.cols;
            const double sy = static_cast<double>(size.height) / bgr.rows;
            for (auto& o : objects) {
                o.centre_x_px = (o.centre_x_px + 0.5) * sx - 0.5;
                o.centre_y_px = (o.centre_y_px + 0.5) * sy - 0.5;
                o.box = {static_cast<int>(o.box.x_min * sx), static_cast<int>(o.box.y_min * sy),
                         static_cast<int>((o.box.x_max + 1) * sx) - 1,
                         static_cast<int>((o.box.y_max + 1) * sy) - 1};
            }
            cv::Mat scaled;
            cv::resize(bgr, scaled, size, 0, 0, cv::INTER_AREA);
            bgr = scaled;
        }
        trainer.AddImage(bgr, objects, CameraModelOfImage(camera_config, image));
        ++used;
    }
    if (unreadable > 0) {
        std::fprintf(stderr, "forager train-detector: %d image(s) listed in labels.csv unreadable\n",
                     unreadable);
    }
    perception::DetectorTrainingReport report;
    auto models = trainer.Train(&error, &report);
    if (!models) {
        std::fprintf(stderr, "forager train-detector: training failed: %s\n", error.c_str());
        return kExitFailure;
    }
    if (!SaveDetectorModels(*models, out_dir, &error)) {
        std::fprintf(stderr, "forager train-detector: %s\n", error.c_str());
        return kExitFailure;
    }
    int pitched = 0;
    for (const auto& image : dataset->images) pitched += image.camera_pitch_rad ? 1 : 0;
    std::printf("images: %d (%d with samples), labels.csv rows skipped: %d\n", used,
                report.object_images, dataset->skipped_rows);
    std::printf("camera pitch from views.csv for %d of %zu images (rows skipped: %d), the "
                "configured mount's for the rest\n",
                pitched, dataset->images.size(), dataset->skipped_view_rows);
    std::printf("presence detection: %d principal components\n", report.presence_components);
    std::printf("localization: %d candidates, %d on samples, %d ignored, %d samples missed\n",
                report.candidates, report.matched_candidates, report.ignored_candidates,
                report.missed_objects);
    std::printf("classifier: %d training blobs (", report.classifier.samples);
    for (int c = 0; c < perception::kDetectionClassCount; ++c) {
        std::printf("%s%s %d", c ? ", " : "", perception::ToString(static_cast<perception::DetectionClass>(c)),
                    report.classifier.samples_per_class[static_cast<std::size_t>(c)]);
    }
    std::printf("), C = %g, cross-validated F1 %.3f, %d support vectors\n",
                report.classifier.chosen_c, report.classifier.cv_f1,
                report.classifier.support_vectors);
    std::printf("models: %s (presence.yaml, classifier.yaml)\n", out_dir.c_str());
    return kExitOk;
}

}  // namespace forager::mission
