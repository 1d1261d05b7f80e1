#include "scene/reconstruction.h"

#include <gtest/gtest.h>

#include "util/error.h"

namespace anchorloc {
namespace {

Camera MakeCamera(camera_t camera_id) {
  Camera camera;
  camera.camera_id = camera_id;
  camera.model_id = CameraModelId::kSimplePinhole;
  camera.width = 640;
  camera.height = 480;
  camera.params = {500.0, 320.0, 240.0};
  return camera;
}

Image MakeImage(image_t image_id, camera_t camera_id, size_t num_points2D) {
  Image image;
  image.image_id = image_id;
  image.camera_id = camera_id;
  image.name = "image_" + std::to_string(image_id) + ".png";
  image.points2D.resize(num_points2D);
  for (size_t i = 0; i < num_points2D; ++i) {
    image.points2D[i].xy = Eigen::Vector2d(static_cast<double>(i), 2.0 * i);
  }
  return image;
}

// Two cameras, images 7 and 3 (inserted in that order), 5 points2D each.
Reconstruction MakeTwoImageReconstruction() {
  Reconstruction reconstruction;
  reconstruction.AddCamera(MakeCamera(2));
  reconstruction.AddCamera(MakeCamera(1));
  reconstruction.AddImage(MakeImage(7, 2, 5));
  reconstruction.AddImage(MakeImage(3, 1, 5));
  return reconstruction;
}

TEST(Reconstruction, KeepsInsertionOrder) {
  const Reconstruction reconstruction = MakeTwoImageReconstruction();
  EXPECT_EQ(reconstruction.CameraIds(), (std::vector<camera_t>{2, 1}));
  EXPECT_EQ(reconstruction.ImageIds(), (std::vector<image_t>{7, 3}));
  Reconstruction points = MakeTwoImageReconstruction();
  points.AddPoint3DWithId(40, Point3D());
  points.AddPoint3DWithId(5, Point3D());
  points.AddPoint3DWithId(17, Point3D());
  EXPECT_EQ(points.Point3DIds(), (std::vector<point3D_t>{40, 5, 17}));
}

TEST(Reconstruction, AddersRejectTakenIdsAndMissingCameras) {
  Reconstruction reconstruction = MakeTwoImageReconstruction();
  EXPECT_THROW(reconstruction.AddCamera(MakeCamera(1)), Error);
  EXPECT_THROW(reconstruction.AddImage(MakeImage(7, 1, 0)), Error);
  EXPECT_THROW(reconstruction.AddImage(MakeImage(8, 99, 0)), Error);
  reconstruction.AddPoint3DWithId(4, Point3D());
  EXPECT_THROW(reconstruction.AddPoint3DWithId(4, Point3D()), Error);
  EXPECT_THROW(reconstruction.AddPoint3DWithId(kInvalidPoint3DId, Point3D()), Error);
  EXPECT_EQ(reconstruction.NumCameras(), 2u);
  EXPECT_EQ(reconstruction.NumImages(), 2u);
  EXPECT_EQ(reconstruction.NumPoints3D(), 1u);
}

TEST(Reconstruction, GettersThrowNamingMissingIds) {
  Reconstruction reconstruction = MakeTwoImageReconstruction();
  try {
    reconstruction.GetImage(12);
    FAIL() << "expected an error";
  } catch (const Error& error) {
    EXPECT_NE(std::string(error.what()).find("image 12"), std::string::npos);
  }
  EXPECT_THROW(reconstruction.GetCamera(5), Error);
  EXPECT_THROW(reconstruction.GetPoint3D(1), Error);
  EXPECT_EQ(reconstruction.GetImage(3).camera_id, 1u);
  ASSERT_NE(reconstruction.FindImageWithName("image_3.png"), nullptr);
  EXPECT_EQ(reconstruction.FindImageWithName("image_3.png")->image_id, 3u);
  EXPECT_EQ(reconstruction.FindImageWithName("missing.png"), nullptr);
}

TEST(Reconstruction, AddPoint3DLinksTrackAndTakesFreshIds) {
  Reconstruction reconstruction = MakeTwoImageReconstruction();
  reconstruction.AddPoint3DWithId(10, Point3D());
  const point3D_t id = reconstruction.AddPoint3D(Eigen::Vector3d(1, 2, 3), {{7, 0}, {3, 4}});
  EXPECT_EQ(id, 11u);
  EXPECT_EQ(reconstruction.GetImage(7).points2D[0].point3D_id, id);
  EXPECT_EQ(reconstruction.GetImage(3).points2D[4].point3D_id, id);
  EXPECT_EQ(reconstruction.GetImage(7).NumPoints3D(), 1u);
  EXPECT_EQ(reconstruction.NumObservations(), 2u);
  EXPECT_EQ(reconstruction.GetPoint3D(id).xyz, Eigen::Vector3d(1, 2, 3));
  reconstruction.AddObservation(id, {7, 2});
  EXPECT_EQ(reconstruction.GetImage(7).points2D[2].point3D_id, id);
  EXPECT_EQ(reconstruction.GetPoint3D(id).track.size(), 3u);
  reconstruction.CheckConsistency("test");
}

TEST(Reconstruction, AddPoint3DRejectsBadTracksWithoutSideEffects) {
  Reconstruction reconstruction = MakeTwoImageReconstruction();
  const point3D_t id = reconstruction.AddPoint3D(Eigen::Vector3d::Zero(), {{7, 1}});
  // Element 0 is fine; element 1 is taken, so nothing may be linked.
  EXPECT_THROW(reconstruction.AddPoint3D(Eigen::Vector3d::Zero(), {{3, 0}, {7, 1}}), Error);
  EXPECT_FALSE(reconstruction.GetImage(3).points2D[0].HasPoint3D());
  EXPECT_THROW(reconstruction.AddPoint3D(Eigen::Vector3d::Zero(), {{3, 5}}), Error);
  EXPECT_THROW(reconstruction.AddPoint3D(Eigen::Vector3d::Zero(), {{9, 0}}), Error);
  EXPECT_THROW(reconstruction.AddPoint3D(Eigen::Vector3d::Zero(), {{3, 2}, {3, 2}}), Error);
  EXPECT_THROW(reconstruction.AddObservation(id, {7, 1}), Error);
  EXPECT_THROW(reconstruction.AddObservation(id, {3, 99}), Error);
  EXPECT_EQ(reconstruction.NumPoints3D(), 1u);
  EXPECT_EQ(reconstruction.NumObservations(), 1u);
  reconstruction.CheckConsistency("test");
}

TEST(Reconstruction, DeleteObservationUnlinksOneElement) {
  Reconstruction reconstruction = MakeTwoImageReconstruction();
  const point3D_t id = reconstruction.AddPoint3D(Eigen::Vector3d::Zero(), {{7, 0}, {3, 4}});
  reconstruction.AddObservation(id, {7, 2});
  reconstruction.DeleteObservation(7, 0);
  EXPECT_FALSE(reconstruction.GetImage(7).points2D[0].HasPoint3D());
  EXPECT_EQ(reconstruction.GetImage(7).points2D[2].point3D_id, id);
  EXPECT_EQ(reconstruction.GetPoint3D(id).track, (std::vector<TrackElement>{{3, 4}, {7, 2}}));
  EXPECT_THROW(reconstruction.DeleteObservation(7, 0), Error);   // no longer linked
  EXPECT_THROW(reconstruction.DeleteObservation(7, 99), Error);  // no such point2D
  EXPECT_THROW(reconstruction.DeleteObservation(9, 0), Error);   // no such image
  reconstruction.CheckConsistency("test");
}

TEST(Reconstruction, DeleteImageRemovesItsObservationsAndKeepsTheRest) {
  Reconstruction reconstruction = MakeTwoImageReconstruction();
  reconstruction.AddImage(MakeImage(5, 1, 5));
  const point3D_t shared = reconstruction.AddPoint3D(Eigen::Vector3d::Zero(), {{7, 0}, {3, 1}});
  const point3D_t two = reconstruction.AddPoint3D(Eigen::Vector3d::Zero(), {{3, 2}, {5, 0}});
  reconstruction.DeleteImage(3);
  EXPECT_FALSE(reconstruction.ExistsImage(3));
  EXPECT_EQ(reconstruction.ImageIds(), (std::vector<image_t>{7, 5}));
  // The points stay, with short tracks, and the other images keep their links.
  EXPECT_EQ(reconstruction.GetPoint3D(shared).track, (std::vector<TrackElement>{{7, 0}}));
  EXPECT_EQ(reconstruction.GetPoint3D(two).track, (std::vector<TrackElement>{{5, 0}}));
  EXPECT_EQ(reconstruction.GetImage(7).points2D[0].point3D_id, shared);
  EXPECT_EQ(reconstruction.NumObservations(), 2u);
  EXPECT_THROW(reconstruction.DeleteImage(3), Error);
  reconstruction.CheckConsistency("test");
  reconstruction.AddImage(MakeImage(3, 1, 5));  // the id can be used again
  EXPECT_EQ(reconstruction.ImageIds(), (std::vector<image_t>{7, 5, 3}));
}

TEST(Reconstruction, DeletePoint3DUnlinksAndKeepsOrder) {
  Reconstruction reconstruction = MakeTwoImageReconstruction();
  std::vector<point3D_t> ids;
  for (point2D_t idx = 0; idx < 5; ++idx) {
    ids.push_back(reconstruction.AddPoint3D(Eigen::Vector3d::Zero(), {{7, idx}, {3, idx}}));
  }
  reconstruction.DeletePoint3D(ids[1]);
  EXPECT_FALSE(reconstruction.GetImage(7).points2D[1].HasPoint3D());
  EXPECT_FALSE(reconstruction.GetImage(3).points2D[1].HasPoint3D());
  EXPECT_EQ(reconstruction.Point3DIds(), (std::vector<point3D_t>{ids[0], ids[2], ids[3], ids[4]}));
  EXPECT_THROW(reconstruction.DeletePoint3D(ids[1]), Error);
  // A deleted id added again appears once, at the end.
  Point3D point3D;
  point3D.track = {{7, 1}, {3, 1}};
  reconstruction.GetImage(7).points2D[1].point3D_id = ids[1];
  reconstruction.GetImage(3).points2D[1].point3D_id = ids[1];
  reconstruction.AddPoint3DWithId(ids[1], point3D);
  EXPECT_EQ(reconstruction.Point3DIds(),
            (std::vector<point3D_t>{ids[0], ids[2], ids[3], ids[4], ids[1]}));
  // Fresh ids never reuse a deleted one.
  reconstruction.DeletePoint3D(ids[4]);
  EXPECT_EQ(reconstruction.AddPoint3D(Eigen::Vector3d::Zero(), {{7, 4}}), ids[4] + 1);
  EXPECT_EQ(reconstruction.NumPoints3D(), 5u);
  reconstruction.CheckConsistency("test");
}

TEST(Reconstruction, DeletingManyPointsCompactsOrder) {
  Reconstruction reconstruction = MakeTwoImageReconstruction();
  for (int i = 0; i < 100; ++i) reconstruction.AddPoint3D(Eigen::Vector3d::Zero(), {});
  for (point3D_t id = 1; id <= 100; id += 2) reconstruction.DeletePoint3D(id);
  const std::vector<point3D_t> ids = reconstruction.Point3DIds();
  ASSERT_EQ(ids.size(), 50u);
  for (size_t i = 0; i < ids.size(); ++i) EXPECT_EQ(ids[i], 2 * (i + 1));
}

// Expects CheckConsistency to throw with `fragment` in the message.
void ExpectInconsistent(const Reconstruction& reconstruction, const std::string& fragment) {
  try {
    reconstruction.CheckConsistency("model");
    FAIL() << "expected an error containing: " << fragment;
  } catch (const Error& error) {
    EXPECT_NE(std::string(error.what()).find(fragment), std::string::npos) << error.what();
  }
}

TEST(Reconstruction, CheckConsistencyNamesEachKindOfBrokenLink) {
  const Reconstruction base = [] {
    Reconstruction reconstruction = MakeTwoImageReconstruction();
    reconstruction.AddPoint3D(Eigen::Vector3d::Zero(), {{7, 0}, {3, 0}});
    return reconstruction;
  }();
  base.CheckConsistency("model");

  Reconstruction missing_camera = base;
  missing_camera.GetImage(7).camera_id = 42;
  ExpectInconsistent(missing_camera, "image 7 refers to camera 42");

  Reconstruction missing_point = base;
  missing_point.GetImage(3).points2D[2].point3D_id = 77;
  ExpectInconsistent(missing_point, "image 3 point2D 2 refers to point3D 77");

  Reconstruction missing_image = base;
  missing_image.GetPoint3D(1).track.push_back({9, 0});
  ExpectInconsistent(missing_image, "point3D 1 track refers to image 9");

  Reconstruction out_of_range = base;
  out_of_range.GetPoint3D(1).track.push_back({7, 5});
  ExpectInconsistent(out_of_range, "point2D 5, but that image has only 5 points2D");

  Reconstruction unlinked = base;
  unlinked.GetPoint3D(1).track.push_back({7, 3});
  ExpectInconsistent(unlinked, "image 7 point2D 3, which model links to no point3D");

  Reconstruction duplicated = base;
  duplicated.GetPoint3D(1).track.push_back({7, 0});
  ExpectInconsistent(duplicated, "track lists image 7 point2D 0 twice");

  Reconstruction untracked = base;
  untracked.GetImage(7).points2D[4].point3D_id = 1;
  ExpectInconsistent(untracked, "image 7 point2D 4 refers to point3D 1, whose track");
}

}  // namespace
}  // namespace anchorloc
