// ReadLabelledDataset: labels.csv and the optional views.csv (each image's
// camera pitch), bad rows counted and skipped; CameraModelOfImage.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>

#include "mission/detector_models.hpp"

namespace {

using namespace forager;
namespace fs = std::filesystem;

class LabelledDatasetFolder : public ::testing::Test {
  protected:
    void SetUp() override {
        dir_ = fs::temp_directory_path() /
               ("forager-labelled-" + std::string(::testing::UnitTest::GetInstance()->current_test_info()->name()));
        fs::remove_all(dir_);
        fs::create_directories(dir_);
        std::ofstream(dir_ / "labels.csv")
            << "file,environment,class,x_min,y_min,x_max,y_max,centre_x,centre_y\n"
               "sand/stone/image_0000.png,sand,stone,10,20,30,40,20.0,30.0\n"
               "sand/background/image_0001.png,sand,background,-1,-1,-1,-1,-1,-1\n"
               "sand/ball/image_0002.png,sand,ball,1,2,3,4,2.0,3.0\n";
    }
    void TearDown() override { fs::remove_all(dir_); }
    fs::path dir_;
};

TEST_F(LabelledDatasetFolder, GivenNoViewsFileWhenReadThenNoImageHasAPitch) {
    std::string error;
    const auto d = mission::ReadLabelledDataset(dir_, &error);
    ASSERT_TRUE(d) << error;
    ASSERT_EQ(d->images.size(), 3u);
    for (const auto& image : d->images) EXPECT_FALSE(image.camera_pitch_rad) << image.file;
    EXPECT_EQ(d->skipped_view_rows, 0);
}

TEST_F(LabelledDatasetFolder, GivenAViewsFileWithBadRowsWhenReadThenGoodRowsSetThePitchAndBadOnesAreCounted) {
    std::ofstream(dir_ / "views.csv") << "file,camera_pitch_rad\n"
                                         "sand/stone/image_0000.png,0.125\n"
                                         "sand/background/image_0001.png,not-a-number\n"
                                         "sand/nowhere/image_0009.png,0.3\n"
                                         "sand/ball/image_0002.png,7.5\n"
                                         "garbage\n";
    std::string error;
    const auto d = mission::ReadLabelledDataset(dir_, &error);
    ASSERT_TRUE(d) << error;
    ASSERT_EQ(d->images.size(), 3u);
    ASSERT_TRUE(d->images[0].camera_pitch_rad);
    EXPECT_DOUBLE_EQ(*d->images[0].camera_pitch_rad, 0.125);
    EXPECT_FALSE(d->images[1].camera_pitch_rad);  // not a number
    EXPECT_FALSE(d->images[2].camera_pitch_rad);  // 7.5 rad is no camera pitch
    EXPECT_EQ(d->skipped_view_rows, 4);           // those two, an unknown file, a short row
    // The labels are untouched by the views.
    ASSERT_EQ(d->images[0].objects.size(), 1u);
    EXPECT_EQ(d->images[0].objects[0].label, perception::DetectionClass::kStone);
}

TEST_F(LabelledDatasetFolder, GivenAnImageWithAPitchWhenItsCameraIsMadeThenOnlyThePitchDiffersFromTheConfiguredOne) {
    mission::CameraSection configured;
    configured.mount.z_m = 0.9;
    configured.mount.pitch_rad = 0.6;
    mission::LabelledImage image;
    EXPECT_DOUBLE_EQ(mission::CameraModelOfImage(configured, image).mount().pitch_rad, 0.6);
    image.camera_pitch_rad = 0.2;
    const auto camera = mission::CameraModelOfImage(configured, image);
    EXPECT_DOUBLE_EQ(camera.mount().pitch_rad, 0.2);
    EXPECT_DOUBLE_EQ(camera.mount().z_m, 0.9);
    EXPECT_DOUBLE_EQ(camera.intrinsics().fx_px, configured.focal_length_px);
}

}  // namespace
