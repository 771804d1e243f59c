// ExportDataset: the paper's data-set layout (environment / class / image),
// labels that match what the images show, determinism.

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <opencv2/imgcodecs.hpp>

#include "hal/sim/camera/dataset_export.hpp"

namespace forager::hal::sim {
namespace {

struct Row {
    std::string file, environment, cls;
    int x_min = 0, y_min = 0, x_max = 0, y_max = 0;
    double cx = 0.0, cy = 0.0;
};

std::vector<Row> ReadLabels(const std::filesystem::path& path, std::string* header) {
    std::ifstream in(path);
    std::vector<Row> rows;
    std::getline(in, *header);
    for (std::string line; std::getline(in, line);) {
        std::stringstream ss(line);
        Row r;
        std::string field;
        std::getline(ss, r.file, ',');
        std::getline(ss, r.environment, ',');
        std::getline(ss, r.cls, ',');
        char comma = 0;
        ss >> r.x_min >> comma >> r.y_min >> comma >> r.x_max >> comma >> r.y_max >> comma >> r.cx >>
            comma >> r.cy;
        rows.push_back(r);
    }
    return rows;
}

std::string ReadBytes(const std::filesystem::path& path) {
    std::ifstream in(path, std::ios::binary);
    return std::string(std::istreambuf_iterator<char>(in), {});
}

class DatasetExport : public ::testing::Test {
  protected:
    void SetUp() override {
        root_ = std::filesystem::path(FORAGER_BINARY_DIR) / "test-tmp" /
                ::testing::UnitTest::GetInstance()->current_test_info()->name();
        std::filesystem::remove_all(root_);
    }
    void TearDown() override { std::filesystem::remove_all(root_); }

    DatasetExportOptions Small(const std::string& folder) const {
        DatasetExportOptions o;
        o.output_dir = (root_ / folder).string();
        o.seed = 5;
        o.environments = {Environment::kGreenGrass, Environment::kSand};
        o.images_per_class = 1;
        o.background_images = 2;
        o.worlds_per_environment = 1;
        return o;
    }
    std::filesystem::path root_;
};

TEST_F(DatasetExport, WritesImagesPerEnvironmentAndClassWithMatchingLabels) {
    // Given a small export over two environments
    const DatasetExportOptions o = Small("a");
    DatasetExportSummary summary;
    // When it runs
    ASSERT_TRUE(ExportDataset(o, &summary));
    // Then every environment has a folder per class with its images
    EXPECT_EQ(summary.images, 2 * (5 + 2));
    for (const char* env : {"green_grass", "sand"}) {
        for (const char* cls : {"hook", "ball", "tube", "stone", "wood"}) {
            EXPECT_TRUE(std::filesystem::exists(std::filesystem::path(o.output_dir) / env / cls / "image_0000.png"))
                << env << "/" << cls;
        }
        EXPECT_TRUE(std::filesystem::exists(std::filesystem::path(o.output_dir) / env / "background" / "image_0001.png"));
    }
    // and labels.csv has a row per labelled sample and per background image,
    // boxes inside the image around their centre, the class of the folder
    std::string header;
    const auto rows = ReadLabels(std::filesystem::path(o.output_dir) / "labels.csv", &header);
    EXPECT_EQ(header, "file,environment,class,x_min,y_min,x_max,y_max,centre_x,centre_y");
    int background = 0;
    std::map<std::string, int> files;
    for (const Row& r : rows) {
        ++files[r.file];
        EXPECT_EQ(r.file.substr(0, r.environment.size()), r.environment);
        const cv::Mat image = cv::imread((std::filesystem::path(o.output_dir) / r.file).string());
        ASSERT_FALSE(image.empty()) << r.file;
        EXPECT_EQ(image.cols, 640);
        EXPECT_EQ(image.rows, 480);
        if (r.cls == "background") {
            ++background;
            EXPECT_NE(r.file.find("/background/"), std::string::npos);
            EXPECT_EQ(r.x_min, -1);
            continue;
        }
        EXPECT_NE(r.file.find("/" + r.cls + "/"), std::string::npos) << r.file;
        EXPECT_GE(r.x_min, 0);
        EXPECT_GE(r.y_min, 0);
        EXPECT_LE(r.x_max, 639);
        EXPECT_LE(r.y_max, 479);
        EXPECT_LE(r.x_min, r.cx);
        EXPECT_GE(r.x_max, r.cx);
        EXPECT_LE(r.y_min, r.cy);
        EXPECT_GE(r.y_max, r.cy);
    }
    EXPECT_EQ(background, 4);
    EXPECT_EQ(static_cast<int>(rows.size()) - background, summary.labelled_samples);
    EXPECT_EQ(files.size(), 14u);
    // and views.csv gives each image the pitch its camera had, the mount's
    // within the jitter for sample and background views alike (the rover's views)
    std::ifstream views(std::filesystem::path(o.output_dir) / "views.csv");
    std::string line;
    std::getline(views, line);
    EXPECT_EQ(line, "file,camera_pitch_rad");
    std::map<std::string, double> pitch;
    while (std::getline(views, line)) {
        const auto comma = line.find(',');
        ASSERT_NE(comma, std::string::npos) << line;
        pitch[line.substr(0, comma)] = std::stod(line.substr(comma + 1));
    }
    EXPECT_EQ(pitch.size(), files.size());
    for (const auto& [file, count] : files) {
        ASSERT_EQ(pitch.count(file), 1u) << file;
        EXPECT_NEAR(pitch[file], o.camera.mount.pitch_rad, o.pitch_jitter_rad + 1e-6) << file;
    }
}

TEST_F(DatasetExport, TheSameOptionsWriteTheSameFiles) {
    ASSERT_TRUE(ExportDataset(Small("a")));
    ASSERT_TRUE(ExportDataset(Small("b")));
    for (const char* file : {"labels.csv", "sand/tube/image_0000.png", "green_grass/background/image_0001.png"}) {
        EXPECT_EQ(ReadBytes(root_ / "a" / file), ReadBytes(root_ / "b" / file)) << file;
    }
}

TEST_F(DatasetExport, BadOptionsAreRefused) {
    DatasetExportOptions o = Small("c");
    o.output_dir.clear();
    EXPECT_FALSE(ExportDataset(o));
    o = Small("c");
    o.min_range_m = 0.0;
    EXPECT_FALSE(ExportDataset(o));
    o = Small("c");
    o.images_per_class = -1;
    EXPECT_FALSE(ExportDataset(o));
}

}  // namespace
}  // namespace forager::hal::sim
