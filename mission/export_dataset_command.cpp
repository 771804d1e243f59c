#include "mission/export_dataset_command.hpp"

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <sstream>

#include "hal/sim/camera/dataset_export.hpp"
#include "mission/args.hpp"
#include "mission/cli.hpp"
#include "mission/config/config_schema.hpp"
#include "mission/config/rover_config.hpp"
#include "mission/hal_factory.hpp"

namespace forager::mission {

namespace {

using hal::sim::Environment;

std::vector<Environment> ParseEnvironments(const std::string& list) {
    std::vector<Environment> out;
    std::stringstream in(list);
    std::string item;
    while (std::getline(in, item, ',')) {
        bool known = false;
        for (Environment e :
             {Environment::kGreenGrass, Environment::kSand, Environment::kPatchyBrownGrass}) {
            if (item == hal::sim::ToString(e)) {
                known = true;
                // A repeated name would export the same images twice.
                if (std::find(out.begin(), out.end(), e) == out.end()) out.push_back(e);
            }
        }
        if (!known) {
            throw UsageError("--environments: unknown environment '" + item +
                             "' (green_grass, sand, patchy_brown_grass)");
        }
    }
    if (out.empty()) throw UsageError("--environments: no environment named");
    return out;
}

}  // namespace

std::string ExportDatasetHelp() {
    return "options:\n"
           "  -o, --out DIR             output folder (required; created when missing)\n"
           "  --seed N                  worlds, views and noise (default 1): the same options\n"
           "                            write the same files\n"
           "  --images-per-class N      images per environment and sample class (default 20)\n"
           "  --background N            background-only images per environment (default 40)\n"
           "  --environments LIST       comma-separated: green_grass,sand,patchy_brown_grass\n"
           "                            (default: all three)\n"
           "  --worlds-per-environment N  worlds the images are spread over (default 2)\n"
           "  --min-range-m M, --max-range-m M  camera-to-sample ground distance of the\n"
           "                            sample views (default 1 to 8): a data set of one\n"
           "                            range band, to measure detection against range\n"
           "  --config FILE             camera of cameras.camera_0 (default: config/rover.yaml)\n"
           "  --set KEY=VALUE           override one configuration value (repeatable)\n"
           "Writes <environment>/<class>/image_NNNN.png and labels.csv\n"
           "(file,environment,class,x_min,y_min,x_max,y_max,centre_x,centre_y; -1 boxes\n"
           "for background images) and views.csv (file,camera_pitch_rad: each image's\n"
           "camera pitch, which train-detector reads).\n";
}

int ExportDatasetCommand(const std::vector<std::string>& argv) {
    hal::sim::DatasetExportOptions options;
    try {
        // "-o DIR" is the short form of "--out DIR".
        std::vector<std::string> expanded;
        for (const std::string& a : argv) expanded.push_back(a == "-o" ? "--out" : a);
        const Args args(expanded, {},
                        {"out", "seed", "images-per-class", "background", "environments",
                         "worlds-per-environment", "min-range-m", "max-range-m", "config",
                         "set"});
        if (!args.positional().empty()) {
            throw UsageError("unexpected argument '" + args.positional().front() + "'");
        }
        const auto out = args.Value("out");
        if (!out || out->empty()) throw UsageError("-o DIR is required");
        options.output_dir = *out;
        if (auto v = args.Integer("seed", 0, 1LL << 53)) {
            options.seed = static_cast<std::uint64_t>(*v);
        }
        if (auto v = args.Integer("images-per-class", 0, 100000)) {
            options.images_per_class = static_cast<int>(*v);
        }
        if (auto v = args.Integer("background", 0, 100000)) {
            options.background_images = static_cast<int>(*v);
        }
        if (auto v = args.Integer("worlds-per-environment", 1, 1000)) {
            options.worlds_per_environment = static_cast<int>(*v);
        }
        if (auto v = args.Value("environments")) options.environments = ParseEnvironments(*v);
        if (auto v = args.Number("min-range-m", 0.1, 100.0)) options.min_range_m = *v;
        if (auto v = args.Number("max-range-m", 0.1, 100.0)) options.max_range_m = *v;
        // As ExportDataset checks, but a usage error here rather than a failed export.
        if (options.min_range_m > options.max_range_m) {
            throw UsageError("--min-range-m must not exceed --max-range-m");
        }

        RoverConfig config;
        ConfigSchema schema;
        BindRoverConfig(&config, &schema);
        const std::string path = args.Value("config").value_or(DefaultConfigPath());
        schema.ApplyFile(path);
        schema.ApplyOverrides(args.Values("set"));
        const auto problems = CheckRoverConfig(config);
        if (!problems.empty()) {
            std::fprintf(stderr, "%s: inconsistent configuration:\n", path.c_str());
            for (const auto& p : problems) std::fprintf(stderr, "  %s\n", p.c_str());
            return kExitUsage;
        }
        if (!config.cameras.empty()) {
            options.camera = SimCameraSpecOf(config.cameras.front());
        }
    } catch (const UsageError& e) {
        std::fprintf(stderr, "forager export-dataset: %s\n\nusage: forager export-dataset "
                             "-o DIR [options]\n%s",
                     e.what(), ExportDatasetHelp().c_str());
        return kExitUsage;
    } catch (const ConfigError& e) {
        std::fprintf(stderr, "%s\n", e.what());
        return kExitUsage;
    }

    hal::sim::DatasetExportSummary summary;
    const hal::Status s = hal::sim::ExportDataset(options, &summary);
    std::printf("%d images, %d labelled samples, %d rejected views in %s\n", summary.images,
                summary.labelled_samples, summary.rejected_views,
                std::filesystem::absolute(options.output_dir).c_str());
    if (!s.ok()) {
        std::fprintf(stderr, "forager export-dataset: %s\n", s.message().c_str());
        return kExitFailure;
    }
    return kExitOk;
}

}  // namespace forager::mission
