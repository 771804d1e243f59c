#include "hal/sim/camera/dataset_export.hpp"

#include <array>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>
#include <numbers>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <sstream>
#include <system_error>

#include "hal/sim/world/random.hpp"

namespace forager::hal::sim {

namespace {

constexpr double kPi = std::numbers::pi;

// A field like the paper's test sites: open ground of the environment with
// a few trees, shrubs and rocks, confusers, and three samples of each class.
WorldConfig DatasetWorld(Environment environment, std::uint64_t seed, double sun_azimuth_deg,
                         double sun_elevation_deg) {
    WorldConfig c;
    c.source = "<data-set export>";
    c.name = std::string("dataset-") + ToString(environment);
    c.seed = seed;
    c.environment = environment;
    c.boundary.size_x_m = 50.0;
    c.boundary.size_y_m = 50.0;
    c.terrain.margin_m = 15.0;
    c.terrain.hill_amplitude_m = 0.3;
    c.terrain.hill_wavelength_m = 25.0;
    c.ground.patch_size_m = 5.0;
    c.ground.secondary_fraction = 0.12;
    TreeGroup trees;
    trees.count = 3;
    trees.min_gap_m = 4.0;
    c.obstacles.trees.push_back(trees);
    ShrubGroup shrubs;
    shrubs.count = 8;
    shrubs.placement = Placement::kPerimeter;
    shrubs.min_gap_m = 0.5;
    c.obstacles.shrubs.push_back(shrubs);
    RockGroup rocks;
    rocks.count = 4;
    rocks.min_gap_m = 3.0;
    c.obstacles.rocks.push_back(rocks);
    c.samples.count = 3 * kSampleClassCount;
    c.samples.min_separation_m = 6.0;
    c.samples.obstacle_clearance_m = 1.5;
    c.samples.boundary_margin_m = 4.0;
    c.samples.start_clearance_m = 3.0;
    c.confusers.flowers = environment == Environment::kSand ? 15 : 60;
    c.confusers.glare = 8;
    c.confusers.dry_grass = environment == Environment::kSand ? 2 : 8;
    c.confusers.sand = environment == Environment::kSand ? 0 : 4;
    c.sun.azimuth_deg = sun_azimuth_deg;
    c.sun.elevation_deg = sun_elevation_deg;
    return c;
}

Eigen::Isometry3d CameraPose(const World& world, const SimCameraSpec& camera, double x, double y,
                             double yaw, double pitch) {
    Eigen::Isometry3d base = Eigen::Isometry3d::Identity();
    base.linear() = RotationFromRpy(0.0, 0.0, yaw);
    base.translation() = Eigen::Vector3d(x, y, world.HeightAt(x, y));
    Eigen::Isometry3d mount = Eigen::Isometry3d::Identity();
    mount.linear() = RotationFromRpy(0.0, pitch, 0.0);
    mount.translation() = Eigen::Vector3d(camera.mount.x_m, camera.mount.y_m, camera.mount.z_m);
    return base * mount;
}

Status WritePng(const std::filesystem::path& path, CameraFrame* frame) {
    const cv::Mat rgb(frame->height, frame->width, CV_8UC3, frame->pixels.data(), frame->stride);
    cv::Mat bgr;
    cv::cvtColor(rgb, bgr, cv::COLOR_RGB2BGR);
    bool ok = false;
    try {
        ok = cv::imwrite(path.string(), bgr);
    } catch (const cv::Exception& e) {
        return Status::Error("cannot write " + path.string() + ": " + e.what());
    }
    if (!ok) return Status::Error("cannot write " + path.string());
    return Status::Ok();
}

std::string ImageName(int index) {
    char name[32];
    std::snprintf(name, sizeof name, "image_%04d.png", index);
    return name;
}

// Geometric draws per attempt at a sample view, before it counts as rejected.
constexpr int kGeometryDraws = 400;

class Exporter {
  public:
    Exporter(const DatasetExportOptions& options, std::ofstream* labels, std::ofstream* views,
             DatasetExportSummary* summary)
        : o_(options), labels_(labels), views_(views), summary_(summary) {}

    Status ExportEnvironment(Environment env, std::uint64_t env_seed) {
        const std::filesystem::path env_dir = std::filesystem::path(o_.output_dir) / ToString(env);
        std::array<int, kSampleClassCount> per_class{};
        int backgrounds = 0;
        const int worlds = std::max(1, o_.worlds_per_environment);
        Rng rng(env_seed);
        for (int w = 0; w < worlds; ++w) {
            const double elevation = rng.Uniform(o_.sun_elevation_deg.min, o_.sun_elevation_deg.max);
            const double azimuth = rng.Uniform(0.0, 360.0);
            const std::uint64_t world_seed = rng.NextU64();
            std::unique_ptr<World> world;
            try {
                world = std::make_unique<World>(GenerateWorld(DatasetWorld(env, world_seed, azimuth, elevation)));
            } catch (const std::exception& e) {
                return Status::Error(std::string("data-set world for ") + ToString(env) + ": " + e.what());
            }
            auto scene = std::make_shared<const CameraScene>(*world);
            CameraRenderOptions render;
            render.noise_seed = rng.NextU64();
            CameraRenderer renderer(scene, o_.camera, render);
            // This world's share of the images: an even split, the rest to the last world.
            auto share = [&](int total) { return total / worlds + (w == worlds - 1 ? total % worlds : 0); };
            for (int c = 0; c < kSampleClassCount; ++c) {
                const auto cls = static_cast<SampleClass>(c);
                for (int k = 0; k < share(o_.images_per_class); ++k) {
                    const std::filesystem::path path =
                        env_dir / DatasetClassName(cls) / ImageName(per_class[static_cast<std::size_t>(c)]++);
                    if (Status s = SampleImage(*world, &renderer, cls, &rng, env, path); !s) return s;
                }
            }
            for (int k = 0; k < share(o_.background_images); ++k) {
                const std::filesystem::path path = env_dir / "background" / ImageName(backgrounds++);
                if (Status s = BackgroundImage(*world, &renderer, &rng, env, path); !s) return s;
            }
        }
        return Status::Ok();
    }

  private:
    CameraFrame NewFrame(Rng* rng) {
        CameraFrame f;
        f.width = o_.camera.width_px;
        f.height = o_.camera.height_px;
        f.format = PixelFormat::kRgb8;
        f.stride = static_cast<std::size_t>(f.width) * 3;
        f.pixels.assign(f.stride * static_cast<std::size_t>(f.height), 0);
        f.exposure_s = o_.exposure_s * rng->Uniform(1.0 - o_.exposure_variation, 1.0 + o_.exposure_variation);
        f.gain_db = o_.gain_db;
        f.time = TimeFromSeconds(static_cast<double>(frame_counter_++) / 15.0);
        return f;
    }

    Status SampleImage(const World& world, CameraRenderer* renderer, SampleClass cls, Rng* rng,
                       Environment env, const std::filesystem::path& path) {
        std::vector<std::uint32_t> candidates;
        for (std::uint32_t id : world.samples()) {
            if (world.objects()[id].sample_class == cls) candidates.push_back(id);
        }
        if (candidates.empty()) {
            return Status::Error(std::string("no ") + DatasetClassName(cls) + " sample in the " +
                                 ToString(env) + " world");
        }
        const SimCameraSpec& cam = o_.camera;
        for (int attempt = 0; attempt < o_.max_attempts_per_image; ++attempt) {
            const WorldObject& target = world.objects()[candidates[rng->Below(candidates.size())]];
            // The camera at its mount pitch give or take the jitter, as on the
            // rover: draw a range, a bearing, a column and the jitter until the
            // sample falls on a row of the frame (cheap, before any rendering).
            double range = 0.0, bearing = 0.0, u = 0.0, pitch = 0.0, x = 0.0, y = 0.0;
            bool in_frame = false;
            for (int draw = 0; draw < kGeometryDraws && !in_frame; ++draw) {
                range = rng->Uniform(o_.min_range_m, o_.max_range_m);
                bearing = rng->Uniform(-kPi, kPi);  // from the rover to the sample
                u = rng->Uniform(0.15, 0.85) * cam.width_px;
                pitch = cam.mount.pitch_rad + rng->Uniform(-o_.pitch_jitter_rad, o_.pitch_jitter_rad);
                x = target.position.x() - range * std::cos(bearing);
                y = target.position.y() - range * std::sin(bearing);
                if (!world.terrain().Contains(x, y)) continue;
                const double eye_z = world.HeightAt(x, y) + cam.mount.z_m;
                const double centre_z = target.position.z() + 0.5 * target.size_m.z();
                const double depression = std::atan2(eye_z - centre_z, range);
                const double v = cam.principal_y_px +
                                 cam.focal_length_px * std::tan(depression - pitch);
                in_frame = depression - pitch > -1.2 && depression - pitch < 1.2 &&
                           v >= 0.03 * cam.height_px && v <= 0.97 * cam.height_px;
            }
            if (!in_frame || world.Collides(x, y, 0.5)) {
                ++summary_->rejected_views;
                continue;
            }
            // Turn so the sample is right of centre by the pixel offset.
            const double yaw = bearing + std::atan((u - cam.principal_x_px) / cam.focal_length_px);
            CameraFrame frame = NewFrame(rng);
            FrameTruth truth;
            renderer->RenderFromCamera(CameraPose(world, cam, x, y, yaw, pitch), &frame, &truth);
            bool target_seen = false, other_class = false;
            for (const VisibleObject& vis : truth.objects) {
                if (vis.kind != ObjectKind::kSample) continue;
                if (vis.sample_class != cls) other_class = true;
                if (vis.sample_class == cls && vis.pixel_count >= o_.min_sample_pixels) target_seen = true;
            }
            if (!target_seen || other_class) {
                ++summary_->rejected_views;
                continue;
            }
            if (Status s = Save(path, &frame); !s) return s;
            View(path, pitch);
            for (const VisibleObject& vis : truth.objects) {
                if (vis.kind != ObjectKind::kSample) continue;
                Row(path, env, DatasetClassName(vis.sample_class), vis);
                ++summary_->labelled_samples;
            }
            return Status::Ok();
        }
        return Status::Error("no view of a " + std::string(DatasetClassName(cls)) + " sample in " +
                             std::to_string(o_.max_attempts_per_image) + " tries for " + path.string());
    }

    Status BackgroundImage(const World& world, CameraRenderer* renderer, Rng* rng,
                           Environment env, const std::filesystem::path& path) {
        const Eigen::Vector2d lo = world.boundary().Min(), hi = world.boundary().Max();
        for (int attempt = 0; attempt < o_.max_attempts_per_image; ++attempt) {
            const double x = rng->Uniform(lo.x(), hi.x()), y = rng->Uniform(lo.y(), hi.y());
            const double yaw = rng->Uniform(-kPi, kPi);
            const double pitch =
                o_.camera.mount.pitch_rad + rng->Uniform(-o_.pitch_jitter_rad, o_.pitch_jitter_rad);
            if (!world.InsideBoundary(x, y) || world.Collides(x, y, 0.5)) {
                ++summary_->rejected_views;
                continue;
            }
            CameraFrame frame = NewFrame(rng);
            FrameTruth truth;
            renderer->RenderFromCamera(CameraPose(world, o_.camera, x, y, yaw, pitch), &frame, &truth);
            bool sample = false;
            for (const VisibleObject& vis : truth.objects) sample = sample || vis.kind == ObjectKind::kSample;
            if (sample) {
                ++summary_->rejected_views;
                continue;
            }
            if (Status s = Save(path, &frame); !s) return s;
            View(path, pitch);
            VisibleObject none;
            none.x_min = none.y_min = none.x_max = none.y_max = -1;
            none.centroid_x_px = none.centroid_y_px = -1.0;
            Row(path, env, "background", none);
            return Status::Ok();
        }
        return Status::Error("no background view without samples in " +
                             std::to_string(o_.max_attempts_per_image) + " tries for " + path.string());
    }

    Status Save(const std::filesystem::path& path, CameraFrame* frame) {
        std::error_code ec;
        std::filesystem::create_directories(path.parent_path(), ec);
        if (ec) return Status::Error("cannot create " + path.parent_path().string() + ": " + ec.message());
        if (Status s = WritePng(path, frame); !s) return s;
        ++summary_->images;
        return Status::Ok();
    }

    // The camera's pitch of one image: it is chosen per view, and the camera
    // model of the image (ground range, metres per pixel) needs it.
    void View(const std::filesystem::path& path, double pitch_rad) {
        char pitch[32];
        std::snprintf(pitch, sizeof pitch, "%.6f", pitch_rad);
        *views_ << std::filesystem::relative(path, o_.output_dir).generic_string() << ',' << pitch
                << '\n';
    }

    void Row(const std::filesystem::path& path, Environment env, const char* cls,
             const VisibleObject& vis) {
        char centre[64];
        std::snprintf(centre, sizeof centre, "%.1f,%.1f", vis.centroid_x_px, vis.centroid_y_px);
        *labels_ << std::filesystem::relative(path, o_.output_dir).generic_string() << ',' << ToString(env)
                 << ',' << cls << ',' << vis.x_min << ',' << vis.y_min << ',' << vis.x_max << ','
                 << vis.y_max << ',' << centre << '\n';
    }

    const DatasetExportOptions& o_;
    std::ofstream* labels_;
    std::ofstream* views_;
    DatasetExportSummary* summary_;
    std::uint64_t frame_counter_ = 0;
};

}  // namespace

const char* DatasetClassName(SampleClass c) { return ToString(c); }

Status ExportDataset(const DatasetExportOptions& options, DatasetExportSummary* summary) {
    DatasetExportSummary local;
    DatasetExportSummary* out = summary != nullptr ? summary : &local;
    *out = {};
    if (options.output_dir.empty()) return Status::Error("data-set export: no output folder given");
    if (options.images_per_class < 0 || options.background_images < 0) {
        return Status::Error("data-set export: image counts must not be negative");
    }
    if (!(options.min_range_m > 0.0) || !(options.max_range_m >= options.min_range_m)) {
        return Status::Error("data-set export: need 0 < min_range_m <= max_range_m");
    }
    if (options.camera.width_px <= 1 || options.camera.height_px <= 1 ||
        !(options.camera.focal_length_px > 0.0) || !(options.exposure_s > 0.0)) {
        return Status::Error("data-set export: camera geometry, focal length and exposure must be positive");
    }
    std::error_code ec;
    std::filesystem::create_directories(options.output_dir, ec);
    if (ec) return Status::Error("cannot create " + options.output_dir + ": " + ec.message());
    const std::filesystem::path labels_path = std::filesystem::path(options.output_dir) / "labels.csv";
    std::ofstream labels(labels_path, std::ios::trunc);
    if (!labels) return Status::Error("cannot write " + labels_path.string());
    labels << "file,environment,class,x_min,y_min,x_max,y_max,centre_x,centre_y\n";
    const std::filesystem::path views_path = std::filesystem::path(options.output_dir) / "views.csv";
    std::ofstream views(views_path, std::ios::trunc);
    if (!views) return Status::Error("cannot write " + views_path.string());
    views << "file,camera_pitch_rad\n";
    Exporter exporter(options, &labels, &views, out);
    for (std::size_t e = 0; e < options.environments.size(); ++e) {
        const Environment env = options.environments[e];
        const std::uint64_t env_seed = HashDraw(options.seed, 0xDA7A5E7u, static_cast<std::uint64_t>(env));
        if (Status s = exporter.ExportEnvironment(env, env_seed); !s) return s;
    }
    labels.flush();
    if (!labels) return Status::Error("cannot write " + labels_path.string());
    views.flush();
    if (!views) return Status::Error("cannot write " + views_path.string());
    return Status::Ok();
}

}  // namespace forager::hal::sim
