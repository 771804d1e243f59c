#include "mission/detect_command.hpp"

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "mission/args.hpp"
#include "mission/cli.hpp"
#include "mission/config/config_schema.hpp"
#include "mission/config/rover_config.hpp"
#include "mission/detector_models.hpp"

namespace forager::mission {

namespace {

std::string Number(double v) {
    if (!std::isfinite(v)) return "null";
    char buffer[32];
    std::snprintf(buffer, sizeof(buffer), "%.6g", v);
    return buffer;
}

std::string JsonString(const std::string& s) {
    std::string out = "\"";
    for (char ch : s) {
        if (ch == '"' || ch == '\\') {
            out += '\\';
            out += ch;
        } else if (static_cast<unsigned char>(ch) < 0x20) {
            char buffer[8];
            std::snprintf(buffer, sizeof(buffer), "\\u%04x", ch);
            out += buffer;
        } else {
            out += ch;
        }
    }
    return out + "\"";
}

std::string Box(const perception::BoxPx& b) {
    // Appends, not "[" + std::string: GCC 12 at -O3 warns falsely (-Wrestrict) on the
    // inlined insert of a literal before a temporary string.
    std::string out = "[";
    out += std::to_string(b.x_min);
    out += ", ";
    out += std::to_string(b.y_min);
    out += ", ";
    out += std::to_string(b.x_max);
    out += ", ";
    out += std::to_string(b.y_max);
    out += "]";
    return out;
}

std::string DetectionsJson(const std::string& image, const cv::Size& original,
                           const cv::Size& scaled, int camera_index,
                           const perception::CascadeTrace& trace,
                           const std::vector<perception::Detection>& detections) {
    std::ostringstream j;
    j << "{\n  \"image\": " << JsonString(image) << ",\n";
    j << "  \"original_size\": [" << original.width << ", " << original.height << "],\n";
    j << "  \"size\": [" << scaled.width << ", " << scaled.height << "],\n";
    j << "  \"camera_index\": " << camera_index << ",\n";
    j << "  \"presence\": {\"ran\": " << (trace.presence_ran ? "true" : "false")
      << ", \"present\": " << (trace.presence.present ? "true" : "false")
      << ", \"posterior\": " << Number(trace.presence.posterior) << "},\n";
    j << "  \"candidates\": [";
    for (std::size_t i = 0; i < trace.candidates.size(); ++i) {
        const auto& c = trace.candidates[i];
        j << (i ? ",\n" : "\n") << "    {\"box\": " << Box(c.box) << ", \"centre\": ["
          << Number(c.centre_x_px) << ", " << Number(c.centre_y_px) << "]";
        if (i < trace.probabilities.size()) {
            const auto& p = trace.probabilities[i];
            j << ", \"class\": " << JsonString(perception::ToString(p.best))
              << ", \"probability\": " << Number(p.best_probability);
        }
        j << "}";
    }
    j << (trace.candidates.empty() ? "],\n" : "\n  ],\n");
    j << "  \"detections\": [";
    for (std::size_t i = 0; i < detections.size(); ++i) {
        const auto& d = detections[i];
        j << (i ? ",\n" : "\n") << "    {\"class\": "
          << JsonString(perception::ToString(d.detection_class))
          << ", \"probability\": " << Number(d.probability) << ", \"box\": " << Box(d.box)
          << ", \"centre\": [" << Number(d.centre_px.x()) << ", " << Number(d.centre_px.y())
          << "], \"bearing_rad\": " << Number(d.bearing_rad)
          << ", \"range_m\": " << Number(d.range_m) << ", \"ground_point_base_m\": ";
        if (d.ground_point_base_m) {
            const auto& g = *d.ground_point_base_m;
            j << "[" << Number(g.x()) << ", " << Number(g.y()) << ", " << Number(g.z()) << "]";
        } else {
            j << "null";
        }
        j << "}";
    }
    j << (detections.empty() ? "]\n}\n" : "\n  ]\n}\n");
    return j.str();
}

void DrawOverlay(cv::Mat* image, const perception::CascadeTrace& trace,
                 const std::vector<perception::Detection>& detections) {
    for (const auto& c : trace.candidates) {
        cv::rectangle(*image, cv::Point(c.box.x_min, c.box.y_min),
                      cv::Point(c.box.x_max, c.box.y_max), cv::Scalar(200, 200, 200), 1);
    }
    for (const auto& d : detections) {
        const cv::Point a(d.box.x_min - 2, d.box.y_min - 2);
        const cv::Point b(d.box.x_max + 2, d.box.y_max + 2);
        cv::rectangle(*image, a, b, cv::Scalar(0, 255, 255), 2);
        char label[96];
        std::snprintf(label, sizeof(label), "%s %.2f %.1fm", perception::ToString(d.detection_class),
                      d.probability, d.range_m);
        cv::putText(*image, label, cv::Point(a.x, std::max(10, a.y - 4)),
                    cv::FONT_HERSHEY_SIMPLEX, 0.4, cv::Scalar(0, 255, 255), 1);
    }
    if (trace.presence_ran && !trace.presence.present) {
        cv::putText(*image, "presence: background", cv::Point(6, 16), cv::FONT_HERSHEY_SIMPLEX,
                    0.45, cv::Scalar(0, 200, 255), 1);
    }
}

}  // namespace

std::string DetectHelp() {
    return "arguments:\n"
           "  IMAGE...              image files (any size; scaled to the camera resolution)\n"
           "options:\n"
           "  -o, --out DIR         output folder: <stem>.json and <stem>_overlay.png per image\n"
           "  --models DIR          presence.yaml and classifier.yaml (default: config/models)\n"
           "  --config FILE         configuration for the camera model (default: config/rover.yaml)\n"
           "  --set KEY=VALUE       override one configuration value (repeatable)\n"
           "  --camera N            which camera's model (cameras.camera_N, default 0)\n"
           "  --no-presence         skip presence detection (every image goes to localization)\n"
           "  --min-probability P   report candidates of a sample class from P (default 0.5)\n";
}

int DetectCommand(const std::vector<std::string>& argv_in) {
    std::vector<std::string> argv = argv_in;
    for (auto& a : argv) {
        if (a == "-o") a = "--out";
    }
    RoverConfig config;
    ConfigSchema schema;
    BindRoverConfig(&config, &schema);
    std::vector<std::string> images;
    std::filesystem::path out_dir, models_dir;
    int camera_index = 0;
    perception::CascadeParams params;
    try {
        const Args args(argv, {"no-presence"},
                        {"out", "models", "config", "set", "camera", "min-probability"});
        images = args.positional();
        if (images.empty()) throw UsageError("no image given");
        if (!args.Value("out")) throw UsageError("no output folder given (-o DIR)");
        out_dir = *args.Value("out");
        models_dir = args.Value("models").value_or(DefaultModelsDir().string());
        camera_index = static_cast<int>(args.Integer("camera", 0, 2).value_or(0));
        params.use_presence = !args.Flag("no-presence");
        params.min_probability = args.Number("min-probability", 0.0, 1.0).value_or(0.5);
        const std::string config_path = args.Value("config").value_or(FindRoverConfigFile());
        if (!config_path.empty()) schema.ApplyFile(config_path);
        schema.ApplyOverrides(args.Values("set"));
    } catch (const UsageError& e) {
        std::fprintf(stderr, "forager detect: %s\n\nusage: forager detect IMAGE... -o DIR\n%s",
                     e.what(), DetectHelp().c_str());
        return kExitUsage;
    } catch (const ConfigError& e) {
        std::fprintf(stderr, "forager detect: configuration error:\n%s\n", e.what());
        return kExitUsage;
    }
    const CameraSection& camera_config = config.cameras[static_cast<std::size_t>(camera_index)];
    const drivers::camera::CameraModel camera = CameraModelFromConfig(camera_config);
    if (!camera.Valid()) {
        std::fprintf(stderr, "forager detect: camera_%d has an invalid camera model\n",
                     camera_index);
        return kExitUsage;
    }
    std::string error;
    auto models = LoadDetectorModels(models_dir, &error);
    if (!models) {
        std::fprintf(stderr, "forager detect: cannot load the detection models: %s\n",
                     error.c_str());
        return kExitFailure;
    }
    std::error_code ec;
    std::filesystem::create_directories(out_dir, ec);
    if (ec) {
        std::fprintf(stderr, "forager detect: %s: %s\n", out_dir.c_str(), ec.message().c_str());
        return kExitFailure;
    }
    perception::DetectionCascade cascade(params, std::move(models->classifier),
                                         std::move(models->presence));
    const cv::Size size(camera_config.width_px, camera_config.height_px);
    int failures = 0;
    perception::CascadeTrace trace;
    std::vector<perception::Detection> detections;
    for (const auto& image_path : images) {
        const cv::Mat original = cv::imread(image_path, cv::IMREAD_COLOR);
        if (original.empty()) {
            std::fprintf(stderr, "forager detect: %s: not a readable image\n", image_path.c_str());
            ++failures;
            continue;
        }
        cv::Mat frame;
        if (original.size() == size) {
            frame = original;
        } else {
            const bool shrink = original.cols > size.width || original.rows > size.height;
            cv::resize(original, frame, size, 0, 0, shrink ? cv::INTER_AREA : cv::INTER_LINEAR);
        }
        cascade.Detect(frame, camera_index, camera, &detections, &trace);
        const std::string stem = std::filesystem::path(image_path).stem().string();
        const auto json_path = out_dir / (stem + ".json");
        std::ofstream json(json_path);
        json << DetectionsJson(image_path, original.size(), size, camera_index, trace, detections);
        json.close();
        cv::Mat overlay = frame.clone();
        DrawOverlay(&overlay, trace, detections);
        const auto overlay_path = out_dir / (stem + "_overlay.png");
        bool written = static_cast<bool>(json);
        try {
            written = cv::imwrite(overlay_path.string(), overlay) && written;
        } catch (const cv::Exception&) {
            written = false;
        }
        if (!written) {
            std::fprintf(stderr, "forager detect: cannot write %s\n", out_dir.c_str());
            ++failures;
            continue;
        }
        std::printf("%s: %zu candidate(s), %zu detection(s)%s\n", image_path.c_str(),
                    trace.candidates.size(), detections.size(),
                    trace.presence_ran && !trace.presence.present ? " (presence: background)"
                                                                  : "");
        for (const auto& d : detections) {
            std::printf("  %-6s p=%.2f at (%.0f, %.0f) bearing %.1f deg, range %.2f m\n",
                        perception::ToString(d.detection_class), d.probability, d.centre_px.x(),
                        d.centre_px.y(), d.bearing_rad * 180.0 / M_PI, d.range_m);
        }
    }
    std::printf("outputs: %s\n", out_dir.c_str());
    return failures ? kExitFailure : kExitOk;
}

}  // namespace forager::mission
