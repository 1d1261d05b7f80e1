#include "inspection/mark_location.h"

#include <cmath>
#include <filesystem>
#include <fstream>

#include <gtest/gtest.h>

#include "geometry/rigid3.h"
#include "scene/camera.h"
#include "util/error.h"

namespace anchorloc {
namespace {

// A flat wall z = 10 covered by a grid of points (x, y in [-3, 3], 0.5
// apart), seen by two frames from z = 0 (at x = 0 and x = 3, looking along
// +z), a reference image from z = 2 and one from behind the wall (z = 20,
// looking back along -z). Every image observes every point it sees.
class FlatWall : public ::testing::Test {
 protected:
  void SetUp() override {
    model_.AddCamera(Camera::Create(1, CameraModelId::kSimplePinhole, 100, 200, 200));
    AddImage(1, "frame1", Rigid3d(Eigen::Quaterniond::Identity(), Eigen::Vector3d(0, 0, 0)));
    AddImage(2, "frame2", Rigid3d(Eigen::Quaterniond::Identity(), Eigen::Vector3d(-3, 0, 0)));
    AddImage(3, "reference_near",
             Rigid3d(Eigen::Quaterniond::Identity(), Eigen::Vector3d(0, 0, -2)));
    // Turned half a turn about y: looks along -z from z = 20.
    const Eigen::Quaterniond back(Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitY()));
    AddImage(4, "reference_behind", Rigid3d(back, -(back * Eigen::Vector3d(0, 0, 20))));
    for (double x = -3.0; x <= 3.0 + 1e-9; x += 0.5) {
      for (double y = -3.0; y <= 3.0 + 1e-9; y += 0.5) {
        const Eigen::Vector3d point(x, y, 10.0);
        std::vector<TrackElement> track;
        for (const image_t image_id : model_.ImageIds()) {
          Image& image = model_.GetImage(image_id);
          const Eigen::Vector3d in_cam = image.cam_from_world * point;
          if (in_cam.z() <= 0.0) continue;
          Point2D point2D;
          point2D.xy = model_.GetCamera(1).ImgFromCam(in_cam);
          image.points2D.push_back(point2D);
          track.push_back({image_id, static_cast<point2D_t>(image.points2D.size() - 1)});
        }
        model_.AddPoint3D(point, track);
      }
    }
  }

  void AddImage(image_t image_id, const std::string& name, const Rigid3d& cam_from_world) {
    Image image;
    image.image_id = image_id;
    image.name = name;
    image.camera_id = 1;
    image.cam_from_world = cam_from_world;
    model_.AddImage(image);
  }

  // The mark of `spot` in a frame: its projection.
  Mark MarkOf(const std::string& frame, const Eigen::Vector3d& spot, const std::string& label) {
    const Image* image = model_.FindImageWithName(frame);
    Mark mark;
    mark.line = 1;
    mark.frame = frame;
    mark.pixel = model_.GetCamera(1).ImgFromCam(image->cam_from_world * spot);
    mark.label = label;
    return mark;
  }

  Reconstruction model_;
  const Eigen::Vector3d spot_{0.7, -0.4, 10.0};
};

// Exact points and marks: the spot to 1e-6 units, the wall's normal facing
// the frame, and a positive uncertainty (the mark's 1 px and the pose).
TEST_F(FlatWall, PlacesAMarkOnTheSurface) {
  const LocatedMark located = LocateMark(model_, MarkOf("frame1", spot_, "a"), {});
  ASSERT_TRUE(located.located) << located.error;
  EXPECT_LT((located.point - spot_).norm(), 1e-6);
  EXPECT_LT((located.normal - Eigen::Vector3d(0, 0, -1)).norm(), 1e-6);
  EXPECT_GT(located.sigma, 0.0);
  EXPECT_GE(located.num_surface_points, 5u);
}

TEST_F(FlatWall, RefusesMarksItCannotPlace) {
  Mark mark = MarkOf("frame1", spot_, "a");
  mark.frame = "not_registered";
  EXPECT_NE(LocateMark(model_, mark, {}).error.find("is not registered"), std::string::npos);
  mark = MarkOf("frame1", spot_, "a");
  mark.pixel = Eigen::Vector2d(-1.0, 50.0);
  EXPECT_NE(LocateMark(model_, mark, {}).error.find("outside the 200 x 200 image"),
            std::string::npos);
  // Off the wall's points (its grid ends at x = 3): too few around the mark.
  mark = MarkOf("frame1", Eigen::Vector3d(9.0, 9.0, 10.0), "a");
  EXPECT_NE(LocateMark(model_, mark, {}).error.find("needed"), std::string::npos);
}

// Two frames mark the spot: it is triangulated and placed to 1e-6 units;
// the listed view is the near reference image (the pixel where it sees the
// spot, its angle to the normal), never the one behind the wall.
TEST_F(FlatWall, CombinesALabelsMarksAndListsItsViews) {
  const std::vector<LocatedMark> marks = {LocateMark(model_, MarkOf("frame1", spot_, "a"), {}),
                                          LocateMark(model_, MarkOf("frame2", spot_, "a"), {})};
  const std::vector<LocatedLabel> labels = CombineLabels(model_, marks, {3, 4}, {});
  ASSERT_EQ(labels.size(), 1u);
  const LocatedLabel& label = labels[0];
  EXPECT_TRUE(label.triangulated);
  EXPECT_EQ(label.marks.size(), 2u);
  EXPECT_TRUE(label.inconsistent.empty());
  EXPECT_LT((label.point - spot_).norm(), 1e-6);
  ASSERT_EQ(label.views.size(), 1u);
  EXPECT_EQ(label.views[0].name, "reference_near");
  EXPECT_LT((label.views[0].pixel -
             model_.GetCamera(1).ImgFromCam(model_.GetImage(3).cam_from_world * spot_))
                .norm(),
            1e-6);
  // The wall's normal against the direction to that camera, (0, 0, 2) - spot.
  const Eigen::Vector3d to_eye = (Eigen::Vector3d(0, 0, 2) - spot_).normalized();
  EXPECT_NEAR(label.views[0].angle_deg, std::acos(-to_eye.z()) * 180.0 / M_PI, 1e-6);
}

// A third mark of the label on another spot 1.5 units away: left out as
// inconsistent with the triangulation of the other two, which still place it.
TEST_F(FlatWall, LeavesOutAMarkFarFromTheOthers) {
  const Eigen::Vector3d elsewhere = spot_ + Eigen::Vector3d(1.5, 0.0, 0.0);
  std::vector<LocatedMark> marks = {LocateMark(model_, MarkOf("frame1", spot_, "a"), {}),
                                    LocateMark(model_, MarkOf("frame2", spot_, "a"), {})};
  // A third frame between the two, marking the other spot.
  AddImage(5, "frame3", Rigid3d(Eigen::Quaterniond::Identity(), Eigen::Vector3d(-1.5, 0, 0)));
  marks.push_back(LocateMark(model_, MarkOf("frame3", elsewhere, "a"), {}));
  ASSERT_TRUE(marks.back().located) << marks.back().error;
  const std::vector<LocatedLabel> labels = CombineLabels(model_, marks, {3}, {});
  ASSERT_EQ(labels.size(), 1u);
  ASSERT_EQ(labels[0].inconsistent.size(), 1u);
  EXPECT_EQ(labels[0].inconsistent[0], 2u);
  EXPECT_LT((labels[0].point - spot_).norm(), 0.05);
}

// Two marks from frames 0.3 units apart (rays 1.7 degrees apart: too little
// to triangulate) whose surface points disagree (the second moved 2 units
// along its ray, as a wrong plane would put it, and less certain): the
// second is left out and the first places the label.
TEST_F(FlatWall, LeavesOutTheLessCertainOfTwoContradictingMarks) {
  AddImage(5, "frame_beside", Rigid3d(Eigen::Quaterniond::Identity(), Eigen::Vector3d(-0.3, 0, 0)));
  std::vector<LocatedMark> marks = {LocateMark(model_, MarkOf("frame1", spot_, "a"), {}),
                                    LocateMark(model_, MarkOf("frame_beside", spot_, "a"), {})};
  ASSERT_TRUE(marks[0].located && marks[1].located);
  marks[1].point -= 2.0 * marks[1].ray;
  marks[1].sigma = 2.0 * marks[0].sigma;
  const std::vector<LocatedLabel> labels = CombineLabels(model_, marks, {3}, {});
  ASSERT_EQ(labels.size(), 1u);
  ASSERT_EQ(labels[0].inconsistent.size(), 1u);
  EXPECT_EQ(labels[0].inconsistent[0], 1u);
  EXPECT_FALSE(labels[0].triangulated);
  ASSERT_EQ(labels[0].marks.size(), 1u);
  // The first mark's ray and tangent plane: the spot to 1e-6 units.
  EXPECT_LT((labels[0].point - spot_).norm(), 1e-6);
}

TEST(ReadMarkList, ReadsGoodLinesAndNamesTheBadOnes) {
  const std::filesystem::path path =
      std::filesystem::temp_directory_path() / "anchorloc_mark_list_test.txt";
  std::ofstream(path) << "# comment\n\nf1.png 10 20 crack\nf2.png 1.5 2\nf3.png x 2\nf4.png 1\n";
  const MarkList list = ReadMarkList(path);
  ASSERT_EQ(list.marks.size(), 2u);
  EXPECT_EQ(list.marks[0].label, "crack");
  EXPECT_EQ(list.marks[1].label, "line_4");
  EXPECT_EQ(list.marks[1].pixel, Eigen::Vector2d(1.5, 2.0));
  ASSERT_EQ(list.errors.size(), 2u);
  EXPECT_NE(list.errors[0].find(":5: x and y must be numbers"), std::string::npos);
  EXPECT_NE(list.errors[1].find(":6: expected 'frame x y [label]', got 2 fields"),
            std::string::npos);
  std::filesystem::remove(path);
  EXPECT_THROW(ReadMarkList(path), Error);
}

}  // namespace
}  // namespace anchorloc
