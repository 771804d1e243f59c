// `forager export-dataset` as someone preparing detector training data meets
// it: a tiny labelled set lands in the folder with one image per requested
// view and a labels row per sample, the same seed writes the same files, and
// bad options are usage errors that write nothing.
#include <gtest/gtest.h>

#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "tests/integration/mission/forager_process.hpp"

namespace {

using Result = forager::testing::ForagerResult;
using forager::testing::ReadWholeFile;

namespace fs = std::filesystem;

Result Export(const std::string& arguments) {
    return forager::testing::RunForager("export-dataset " + arguments);
}

fs::path FreshDir(const std::string& name) {
    const fs::path dir = fs::temp_directory_path() / ("forager-export-" + name);
    fs::remove_all(dir);
    return dir;
}

std::vector<std::string> Lines(const std::string& text) {
    std::vector<std::string> lines;
    std::istringstream in(text);
    for (std::string line; std::getline(in, line);) lines.push_back(line);
    return lines;
}

// One environment, one image per sample class, one background image.
const std::string kTiny =
    "--seed 7 --images-per-class 1 --background 1 --environments sand "
    "--worlds-per-environment 1";

TEST(ExportDataset, TinySetHasAnImagePerClassAndLabelsForEachSample) {
    const fs::path dir = FreshDir("tiny");
    const Result r = Export("-o " + dir.string() + " " + kTiny);
    ASSERT_EQ(r.exit_code, 0) << r.output;
    EXPECT_NE(r.output.find("6 images"), std::string::npos) << r.output;

    for (const char* cls : {"hook", "ball", "tube", "stone", "wood", "background"}) {
        const fs::path folder = dir / "sand" / cls;
        ASSERT_TRUE(fs::is_directory(folder)) << folder;
        int pngs = 0;
        for (const auto& entry : fs::directory_iterator(folder)) {
            if (entry.path().extension() == ".png") ++pngs;
        }
        EXPECT_EQ(pngs, 1) << folder;
    }
    EXPECT_FALSE(fs::exists(dir / "green_grass"));

    const auto lines = Lines(ReadWholeFile(dir / "labels.csv"));
    ASSERT_GE(lines.size(), 7u);  // header, at least one row per class, the background row
    EXPECT_EQ(lines[0], "file,environment,class,x_min,y_min,x_max,y_max,centre_x,centre_y");
    int background_rows = 0;
    for (std::size_t i = 1; i < lines.size(); ++i) {
        EXPECT_EQ(lines[i].rfind("sand/", 0), 0u) << lines[i];
        if (lines[i].find(",background,-1,-1,-1,-1,") != std::string::npos) ++background_rows;
        // Every file a row names exists.
        EXPECT_TRUE(fs::exists(dir / lines[i].substr(0, lines[i].find(',')))) << lines[i];
    }
    EXPECT_EQ(background_rows, 1);
}

TEST(ExportDataset, SameSeedWritesTheSameFiles) {
    const fs::path a = FreshDir("same-a");
    const fs::path b = FreshDir("same-b");
    const std::string small = "--seed 3 --images-per-class 0 --background 2 --environments "
                              "green_grass --worlds-per-environment 1";
    ASSERT_EQ(Export("-o " + a.string() + " " + small).exit_code, 0);
    ASSERT_EQ(Export("--out " + b.string() + " " + small).exit_code, 0);
    EXPECT_EQ(ReadWholeFile(a / "labels.csv"), ReadWholeFile(b / "labels.csv"));
    const fs::path image = fs::path("green_grass") / "background" / "image_0000.png";
    ASSERT_TRUE(fs::exists(a / image));
    EXPECT_EQ(ReadWholeFile(a / image), ReadWholeFile(b / image));
}

// Mean box height (pixels) of the sample rows of a labels.csv.
double MeanBoxHeightPx(const std::string& labels) {
    double sum = 0.0;
    int n = 0;
    const auto lines = Lines(labels);
    for (std::size_t i = 1; i < lines.size(); ++i) {
        std::vector<std::string> cells;
        std::stringstream row(lines[i]);
        for (std::string cell; std::getline(row, cell, ',');) cells.push_back(cell);
        if (cells.size() < 9 || cells[2] == "background") continue;
        sum += std::stod(cells[6]) - std::stod(cells[4]) + 1.0;
        ++n;
    }
    return n > 0 ? sum / n : 0.0;
}

TEST(ExportDataset, ARangeBandPutsTheSamplesThatFarFromTheCamera) {
    const fs::path near = FreshDir("near");
    const fs::path far = FreshDir("far");
    const std::string set = "--seed 7 --images-per-class 2 --background 0 --environments sand "
                            "--worlds-per-environment 1";
    ASSERT_EQ(Export("-o " + near.string() + " " + set + " --min-range-m 1 --max-range-m 1.5")
                  .exit_code, 0);
    ASSERT_EQ(Export("-o " + far.string() + " " + set + " --min-range-m 4 --max-range-m 5")
                  .exit_code, 0);
    const double near_px = MeanBoxHeightPx(ReadWholeFile(near / "labels.csv"));
    const double far_px = MeanBoxHeightPx(ReadWholeFile(far / "labels.csv"));
    ASSERT_GT(far_px, 0.0);
    // Image size goes as 1 / range: three times as far, well under half the size.
    EXPECT_GT(near_px, 2.0 * far_px) << near_px << " px near, " << far_px << " px far";
}

TEST(ExportDataset, BadOptionsAreUsageErrorsAndWriteNothing) {
    const fs::path dir = FreshDir("bad");
    Result r = Export("--seed 1");
    EXPECT_EQ(r.exit_code, 2);
    EXPECT_NE(r.output.find("-o DIR is required"), std::string::npos) << r.output;
    r = Export("-o " + dir.string() + " --environments sand,moon");
    EXPECT_EQ(r.exit_code, 2);
    EXPECT_NE(r.output.find("unknown environment 'moon'"), std::string::npos) << r.output;
    r = Export("-o " + dir.string() + " --images-per-class many");
    EXPECT_EQ(r.exit_code, 2);
    r = Export("-o " + dir.string() + " --min-range-m 5 --max-range-m 4");
    EXPECT_EQ(r.exit_code, 2);
    EXPECT_NE(r.output.find("--min-range-m must not exceed --max-range-m"), std::string::npos)
        << r.output;
    EXPECT_FALSE(fs::exists(dir));
}

}  // namespace
