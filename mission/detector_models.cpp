#include "mission/detector_models.hpp"

#include <charconv>
#include <cmath>
#include <fstream>
#include <map>
#include <sstream>
#include <system_error>
#include <vector>

namespace forager::mission {

namespace {

constexpr std::uintmax_t kMaxModelBytes = 64u << 20;  // far above any real model
constexpr std::uintmax_t kMaxLabelsBytes = 256u << 20;

bool ReadFile(const std::filesystem::path& path, std::uintmax_t max_bytes, std::string* text,
              std::string* error) {
    std::error_code ec;
    if (!std::filesystem::is_regular_file(path, ec)) {
        *error = path.string() + ": missing (not a file)";
        return false;
    }
    const auto size = std::filesystem::file_size(path, ec);
    if (ec || size > max_bytes) {
        *error = path.string() + ": " + (ec ? ec.message() : "too large");
        return false;
    }
    std::ifstream in(path, std::ios::binary);
    if (!in) {
        *error = path.string() + ": cannot be read";
        return false;
    }
    std::ostringstream s;
    s << in.rdbuf();
    *text = s.str();
    return true;
}

bool WriteFile(const std::filesystem::path& path, const std::string& text, std::string* error) {
    std::ofstream out(path, std::ios::binary | std::ios::trunc);
    out << text;
    out.close();
    if (!out) {
        *error = path.string() + ": cannot be written";
        return false;
    }
    return true;
}

std::vector<std::string> SplitCsv(const std::string& line) {
    std::vector<std::string> fields;
    std::string field;
    for (char ch : line) {
        if (ch == ',') {
            fields.push_back(field);
            field.clear();
        } else if (ch != '\r') {
            field.push_back(ch);
        }
    }
    fields.push_back(field);
    return fields;
}

// Each data row of a data-set CSV file as its fields: a first line that
// starts "file," is the header, blank lines are no rows.
template <typename RowFn>
void ForEachCsvRow(const std::string& text, RowFn&& row) {
    std::istringstream in(text);
    std::string line;
    bool first = true;
    while (std::getline(in, line)) {
        const bool header = first && line.rfind("file,", 0) == 0;
        first = false;
        if (header || line.empty() || line == "\r") continue;
        row(SplitCsv(line));
    }
}

template <typename T>
bool ParseNumber(const std::string& s, T* value) {
    if (s.empty()) return false;
    const auto r = std::from_chars(s.data(), s.data() + s.size(), *value);
    return r.ec == std::errc() && r.ptr == s.data() + s.size();
}

}  // namespace

drivers::camera::CameraModel CameraModelFromConfig(const CameraSection& c) {
    drivers::camera::Intrinsics in;
    in.width_px = c.width_px;
    in.height_px = c.height_px;
    in.fx_px = c.focal_length_px;
    in.fy_px = c.focal_length_px;
    in.cx_px = c.principal_x_px;
    in.cy_px = c.principal_y_px;
    drivers::camera::CameraMount m;
    m.x_m = c.mount.x_m;
    m.y_m = c.mount.y_m;
    m.z_m = c.mount.z_m;
    m.roll_rad = c.mount.roll_rad;
    m.pitch_rad = c.mount.pitch_rad;
    m.yaw_rad = c.mount.yaw_rad;
    return drivers::camera::CameraModel(in, m);
}

perception::CascadeParams CascadeParamsFromConfig(const PerceptionSection& perception) {
    perception::CascadeParams params;
    params.min_probability = 0.5 * perception.min_probability;
    params.use_presence = perception.presence_detection;
    params.max_ground_distance_m = 3.0 * perception.max_range_m;
    return params;
}

std::filesystem::path DefaultModelsDir() {
    for (const char* candidate :
         {"config/models", FORAGER_SOURCE_DIR "/config/models", "/etc/forager/models"}) {
        std::error_code ec;
        if (std::filesystem::is_directory(candidate, ec)) return candidate;
    }
    return "config/models";
}

std::optional<perception::DetectorModels> LoadDetectorModels(const std::filesystem::path& dir,
                                                             std::string* error) {
    std::string text, why;
    if (!ReadFile(dir / "presence.yaml", kMaxModelBytes, &text, error)) return std::nullopt;
    auto presence = perception::PresenceDetector::Deserialize(text, &why);
    if (!presence) {
        *error = (dir / "presence.yaml").string() + ": " + why;
        return std::nullopt;
    }
    if (!ReadFile(dir / "classifier.yaml", kMaxModelBytes, &text, error)) return std::nullopt;
    auto classifier = perception::SampleClassifier::Parse(text, &why);
    if (!classifier) {
        *error = (dir / "classifier.yaml").string() + ": " + why;
        return std::nullopt;
    }
    return perception::DetectorModels{std::move(*presence), std::move(*classifier)};
}

bool SaveDetectorModels(const perception::DetectorModels& models, const std::filesystem::path& dir,
                        std::string* error) {
    std::error_code ec;
    std::filesystem::create_directories(dir, ec);
    if (ec) {
        *error = dir.string() + ": " + ec.message();
        return false;
    }
    return WriteFile(dir / "presence.yaml", models.presence.Serialize(), error) &&
           WriteFile(dir / "classifier.yaml", models.classifier.Serialise(), error);
}

std::optional<LabelledDataset> ReadLabelledDataset(const std::filesystem::path& folder,
                                                   std::string* error) {
    std::string text;
    if (!ReadFile(folder / "labels.csv", kMaxLabelsBytes, &text, error)) return std::nullopt;
    LabelledDataset dataset;
    dataset.folder = folder;
    std::map<std::string, std::size_t> index;
    ForEachCsvRow(text, [&](const std::vector<std::string>& f) {
        if (f.size() != 9 || f[0].empty() || f[0].find("..") != std::string::npos ||
            f[0].front() == '/') {
            ++dataset.skipped_rows;
            return;
        }
        const auto cls = perception::ParseDetectionClass(f[2]);
        int box[4];
        double centre[2];
        bool ok = cls.has_value();
        for (int i = 0; ok && i < 4; ++i) ok = ParseNumber(f[3 + static_cast<std::size_t>(i)], &box[i]);
        for (int i = 0; ok && i < 2; ++i) ok = ParseNumber(f[7 + static_cast<std::size_t>(i)], &centre[i]);
        if (!ok) {
            ++dataset.skipped_rows;
            return;
        }
        auto [it, inserted] = index.try_emplace(f[0], dataset.images.size());
        if (inserted) {
            LabelledImage image;
            image.file = f[0];
            image.environment = f[1];
            image.folder_class = *cls;
            dataset.images.push_back(image);
        }
        if (*cls == perception::DetectionClass::kBackground) return;
        if (box[2] < box[0] || box[3] < box[1]) {
            ++dataset.skipped_rows;
            return;
        }
        perception::LabelledObject o;
        o.label = *cls;
        o.box = {box[0], box[1], box[2], box[3]};
        o.centre_x_px = centre[0];
        o.centre_y_px = centre[1];
        dataset.images[it->second].objects.push_back(o);
    });
    if (dataset.images.empty()) {
        *error = (folder / "labels.csv").string() + ": no valid row";
        return std::nullopt;
    }
    // views.csv is optional (real images have none); a bad row loses only its pitch.
    if (std::filesystem::exists(folder / "views.csv")) {
        std::string views;
        if (!ReadFile(folder / "views.csv", kMaxLabelsBytes, &views, error)) return std::nullopt;
        ForEachCsvRow(views, [&](const std::vector<std::string>& f) {
            double pitch = 0.0;
            const auto it = f.size() == 2 ? index.find(f[0]) : index.end();
            if (it == index.end() || !ParseNumber(f[1], &pitch) || !std::isfinite(pitch) ||
                std::abs(pitch) > 1.6) {
                ++dataset.skipped_view_rows;
                return;
            }
            dataset.images[it->second].camera_pitch_rad = pitch;
        });
    }
    return dataset;
}

drivers::camera::CameraModel CameraModelOfImage(const CameraSection& camera,
                                                const LabelledImage& image) {
    CameraSection pitched = camera;
    if (image.camera_pitch_rad) pitched.mount.pitch_rad = *image.camera_pitch_rad;
    return CameraModelFromConfig(pitched);
}

}  // namespace forager::mission
