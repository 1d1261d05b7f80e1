#include "sfm/registration_log.h"

#include <fstream>

#include <gtest/gtest.h>

#include "support/test_support.h"
#include "util/error.h"

namespace anchorloc {
namespace {

TEST(RegistrationLog, ReadsWhatIsWritten) {
  test::TempDir dir("registration_log");
  std::vector<FrameRecord> frames(3);
  frames[0].name = "query/frame_000001.png";
  frames[0].image_id = 7;
  frames[0].registered = true;
  frames[0].method = RegistrationMethod::kAnchor;
  frames[0].num_spatial = 4;
  frames[0].num_retrieval = 20;
  frames[0].num_temporal = 0;
  frames[0].num_correspondences = 310;
  frames[0].num_inliers = 250;
  frames[0].mean_reproj_error_px = 0.75;
  frames[0].time_ms = 12.5;
  frames[1].name = "query/frame_000002.png";
  frames[1].registered = true;
  frames[1].method = RegistrationMethod::kRelocalized;
  frames[1].prior_gated = true;
  frames[1].anchor_jump = 1.5;
  frames[1].anchor_jump_deg = 0.25;
  frames[1].anchor_check = AnchorCheck::kYielded;
  frames[0].confidence = TrackConfidence::kTrusted;
  frames[1].confidence = TrackConfidence::kUnconfirmed;
  frames[2].name = "query/frame_000003.png";
  const std::filesystem::path path = dir.path() / "registration_log.csv";
  WriteRegistrationLog(frames, path);
  const std::vector<FrameRecord> read = ReadRegistrationLog(path);
  ASSERT_EQ(read.size(), 3u);
  for (size_t i = 0; i < 3; ++i) {
    EXPECT_EQ(read[i].name, frames[i].name);
    EXPECT_EQ(read[i].registered, frames[i].registered);
    EXPECT_EQ(read[i].method, frames[i].method);
    EXPECT_EQ(read[i].num_spatial, frames[i].num_spatial);
    EXPECT_EQ(read[i].num_retrieval, frames[i].num_retrieval);
    EXPECT_EQ(read[i].num_correspondences, frames[i].num_correspondences);
    EXPECT_EQ(read[i].num_inliers, frames[i].num_inliers);
    EXPECT_DOUBLE_EQ(read[i].mean_reproj_error_px, frames[i].mean_reproj_error_px);
    EXPECT_DOUBLE_EQ(read[i].time_ms, frames[i].time_ms);
    EXPECT_EQ(read[i].prior_gated, frames[i].prior_gated);
    EXPECT_EQ(read[i].anchor_jump, frames[i].anchor_jump);
    EXPECT_EQ(read[i].anchor_jump_deg, frames[i].anchor_jump_deg);
    EXPECT_EQ(read[i].anchor_check, frames[i].anchor_check);
    EXPECT_EQ(read[i].confidence, frames[i].confidence);
  }
}

TEST(RegistrationLog, MalformedFilesThrowNamingTheLine) {
  test::TempDir dir("registration_log_bad");
  const std::filesystem::path path = dir.path() / "registration_log.csv";
  const auto expect_error = [&](const std::string& text, const std::string& message) {
    std::ofstream(path) << text;
    try {
      ReadRegistrationLog(path);
      ADD_FAILURE() << "no error for: " << text;
    } catch (const Error& error) {
      EXPECT_NE(std::string(error.what()).find(message), std::string::npos) << error.what();
      EXPECT_NE(std::string(error.what()).find(path.string()), std::string::npos) << error.what();
    }
  };
  expect_error("", "empty");
  expect_error("name,how\n", "no 'registered' column");
  expect_error("name,registered,how,inliers\na,1,forward,x\n", ":2: inliers is not a number");
  expect_error("name,registered,how\na,1,sideways\n", ":2: unknown method 'sideways'");
  expect_error("name,registered,how\na,1\n", ":2: 2 fields");
  EXPECT_THROW(ReadRegistrationLog(dir.path() / "missing.csv"), Error);
}

}  // namespace
}  // namespace anchorloc
