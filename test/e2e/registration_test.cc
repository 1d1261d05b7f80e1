// The whole chain on a rendered inspection: synthesize_inspection --preset
// test, scripts/build_reference.sh (stock colmap: features, sequential and
// retrieval matching, mapper, alignment to the millimetre truth; the dataset
// test::TestPresetDataset shares between the end-to-end tests), then our
// anchor_register on the labelled anchors (matched with the reference frames
// labelled as seeing the insert point) and sequential_register on the query
// pass. The frames must register (>= 95%) within 0.3 mm median of the
// truth and none 5 mm off, the reference must come out bit-identical and the database
// untouched, and -h of both commands must list every option with a default.
// The same commands also run on a reference that colmap's point_triangulator
// builds from the true reference poses on the same database: that isolates
// our registration from the mapper's accuracy (repeated parts can fold a
// mapper model onto itself). One reference image of it has no matches, so
// colmap writes it with no points2D, as it does for any image without
// correspondences; the reference must still be accepted.
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "anchors/anchor_io.h"
#include "e2e/labelled_anchors.h"
#include "geometry/rigid3.h"
#include "scene/database.h"
#include "scene/reconstruction_io.h"
#include "support/help_checks.h"
#include "support/reconstruction_checks.h"
#include "support/shared_inputs.h"
#include "support/test_support.h"
#include "util/error.h"
#include "util/file.h"
#include "util/string.h"

namespace anchorloc {
namespace {
namespace fs = std::filesystem;
using test::CommandPath;
using test::ExpectHelpLists;
using test::Median;
using test::PositionErrors;
using test::Quote;
using test::RunCommand;
using test::WithSection;

class RegistrationChain : public test::SharedInputsTest<RegistrationChain> {
 public:
  static constexpr const char* kDirName = "registration_e2e";

  static bool BuildInputs() {
    data_ = test::TestPresetDataset();
    const fs::path data = data_;
    // Anchors: the first query frames labelled as seeing the insert point,
    // matched with the reference frames labelled so.
    test::WriteLabelledAnchors(data / "anchor_labels.txt", 3, Dir());
    num_query_ = test::WriteQueryFrameList(data, Dir() / "frames.txt");
    database_hash_before_ = test::HashFile(data / "database.db");
    BuildTruthPoseReference();
    if (!Run(test::RegistrationChainCommand(ChainPaths(data / "reference", "")))) return false;
    database_hash_after_ = test::HashFile(data / "database.db");
    // Our commands on the truth-pose reference.
    truth_chain_ok_ =
        truth_reference_ok_ &&
        Run(test::RegistrationChainCommand(ChainPaths(Dir() / "truth_reference", "truth_")));
    return true;
  }

  // The chain on the labelled anchors with REFERENCE, into PREFIX + augmented
  // and PREFIX + registered of the suite's folder.
  static test::RegistrationChainPaths ChainPaths(const fs::path& reference,
                                                 const std::string& prefix) {
    test::RegistrationChainPaths paths;
    paths.bin = CommandPath("sequential_register").parent_path();
    paths.database = Data() / "database.db";
    paths.reference = reference;
    paths.anchor_list = Dir() / "anchors.txt";
    paths.place_image_list = Dir() / "place_images.txt";
    paths.image_list = Dir() / "frames.txt";
    paths.augmented = Dir() / (prefix + "augmented");
    paths.registered = Dir() / (prefix + "registered");
    return paths;
  }

  // The reference images at their true poses (database ids and cameras, the
  // true intrinsics), triangulated by colmap point_triangulator, which keeps
  // poses and intrinsics fixed. It opens its database read-write, so it gets
  // a copy (the ids are the same), from which every match of the last
  // reference image outside the place list is deleted.
  static void BuildTruthPoseReference() {
    const Reconstruction truth = ReadReconstruction(Data() / "ground_truth");
    const Camera& true_camera = truth.GetCamera(truth.CameraIds().front());
    Reconstruction input;
    {
      const Database database = Database::Open(Data() / "database.db");
      for (const DatabaseImage& image : database.ReadAllImages()) {
        if (!StringStartsWith(image.name, "db")) continue;
        const Image* true_image = truth.FindImageWithName(image.name);
        if (true_image == nullptr) continue;
        if (!input.ExistsCamera(image.camera_id)) {
          Camera camera = database.ReadCamera(image.camera_id);
          camera.params = true_camera.params;
          input.AddCamera(camera);
        }
        Image reference;
        reference.image_id = image.image_id;
        reference.name = image.name;
        reference.camera_id = image.camera_id;
        reference.cam_from_world = true_image->cam_from_world;
        input.AddImage(reference);
      }
    }
    const fs::path in = Dir() / "truth_reference_input";
    fs::create_directories(in);
    fs::create_directories(Dir() / "truth_reference");
    WriteReconstructionText(input, in);
    const fs::path database_copy = Dir() / "truth_reference_database.db";
    fs::copy_file(Data() / "database.db", database_copy);
    const std::vector<std::string> place = ReadLines(Dir() / "place_images.txt");
    for (const image_t image_id : input.ImageIds()) {
      const std::string& name = input.GetImage(image_id).name;
      if (std::find(place.begin(), place.end(), name) != place.end()) continue;
      if (unmatched_image_id_ == kInvalidImageId || image_id > unmatched_image_id_) {
        unmatched_image_id_ = image_id;
      }
    }
    // COLMAP's pair_id: image_id1 * 2147483647 + image_id2, image_id1 < image_id2.
    const std::string in_pair = StrCat("(pair_id / 2147483647 = ", unmatched_image_id_,
                                       " OR pair_id % 2147483647 = ", unmatched_image_id_, ")");
    if (!Run(StrCat("sqlite3 ", Quote(database_copy), " 'DELETE FROM matches WHERE ", in_pair,
                    "; DELETE FROM two_view_geometries WHERE ", in_pair, ";'"))) {
      return;
    }
    truth_reference_ok_ = Run(
        StrCat("QT_QPA_PLATFORM=offscreen colmap point_triangulator --database_path ",
               Quote(database_copy), " --image_path ", Quote(Data() / "images"), " --input_path ",
               Quote(in), " --output_path ", Quote(Dir() / "truth_reference")));
  }

  static fs::path Data() { return data_; }

  static inline fs::path data_;
  static bool truth_reference_ok_;
  static bool truth_chain_ok_;
  static image_t unmatched_image_id_;
  static uint64_t database_hash_before_;
  static uint64_t database_hash_after_;
  static size_t num_query_;
};

bool RegistrationChain::truth_reference_ok_ = false;
bool RegistrationChain::truth_chain_ok_ = false;
image_t RegistrationChain::unmatched_image_id_ = kInvalidImageId;
uint64_t RegistrationChain::database_hash_before_ = 0;
uint64_t RegistrationChain::database_hash_after_ = 1;
size_t RegistrationChain::num_query_ = 0;

// Position errors (mm) of the named images of `model` against the truth.
// scripts/build_reference.sh: at least 90% of the 160 db1 + db2 frames
// registered, camera centres within 1 mm of the truth (median) and 5 mm (90th
// percentile) after model_aligner, no query frame in the reference; the
// ground truth parses as a COLMAP text model. Seen: 160 of 160, median 0.3 mm.
TEST_F(RegistrationChain, ReferenceIsInTheTruthFrame) {
  const Reconstruction truth = ReadReconstructionText(Data() / "ground_truth");
  ASSERT_EQ(truth.NumImages(), 240u);
  ASSERT_EQ(truth.NumCameras(), 3u);
  const Reconstruction reference = ReadReconstruction(Data() / "reference");
  for (const image_t image_id : reference.ImageIds()) {
    const std::string& name = reference.GetImage(image_id).name;
    EXPECT_TRUE(StringStartsWith(name, "db1/") || StringStartsWith(name, "db2/")) << name;
  }
  const std::vector<double> errors = PositionErrors(reference, truth, "db");
  ASSERT_FALSE(errors.empty());
  EXPECT_GE(errors.size() * 10, 160u * 9) << errors.size() << " of 160";
  EXPECT_LT(Median(errors), 1.0);
  EXPECT_LT(errors[errors.size() * 9 / 10], 5.0);
  std::cout << "reference: " << errors.size() << " of 160 registered, median " << Median(errors)
            << " mm, p90 " << errors[errors.size() * 9 / 10] << " mm; "
            << ReadLines(Data() / "build_reference_timings.txt").back()
            << " (step wall s, cpu s)\n";
}

// The images of `model` for which `keep` holds, with the points that two of
// them still observe (a mapper's model of part of the reference).
template <typename Keep>
Reconstruction SubModel(Reconstruction model, Keep keep) {
  const std::vector<image_t> image_ids = model.ImageIds();
  for (const image_t image_id : image_ids) {
    if (!keep(model.GetImage(image_id).name)) model.DeleteImage(image_id);
  }
  for (const point3D_t point3D_id : model.Point3DIds()) {
    if (model.GetPoint3D(point3D_id).track.size() < 2) model.DeletePoint3D(point3D_id);
  }
  return model;
}

// scripts/colmap_functions.sh's merge_models, as build_reference.sh runs it
// on a mapper's models: the reference cut into db1 but its frames 30 to 39,
// with the first 21 frames of db2 (the larger part); all of db2 (sharing
// those 21); and db1's frames 30 to 39 alone, which share no image with the
// others (colmap's model_merger cannot place them, so they stay out). The
// first two join into one model of 150 images, each within 0.01 mm and 0.01
// degrees of the reference (both parts are in its frame: the similarity
// between them is the identity).
TEST_F(RegistrationChain, MapperModelsThatShareImagesAreJoined) {
  const Reconstruction reference = ReadReconstruction(Data() / "reference");
  ASSERT_EQ(reference.NumImages(), 160u) << "the test needs a whole reference";
  const auto frame = [](const std::string& name) { return std::stoi(name.substr(4, 6)); };
  const auto in_hole = [&](const std::string& name) {
    return StringStartsWith(name, "db1/") && frame(name) >= 30 && frame(name) < 40;
  };
  const std::vector<Reconstruction> parts = {
      SubModel(reference,
               [&](const std::string& name) {
                 return StringStartsWith(name, "db1/") ? !in_hole(name) : frame(name) <= 20;
               }),
      SubModel(reference, [](const std::string& name) { return StringStartsWith(name, "db2/"); }),
      SubModel(reference, in_hole)};
  ASSERT_EQ(parts[0].NumImages(), 91u);
  ASSERT_EQ(parts[2].NumImages(), 10u);
  const fs::path dir = Dir() / "merge_models";
  fs::remove_all(dir);
  for (size_t k = 0; k < parts.size(); ++k) {
    fs::create_directories(dir / "sparse" / std::to_string(k));
    WriteReconstructionBinary(parts[k], dir / "sparse" / std::to_string(k));
  }
  {
    std::ofstream script(dir / "merge.sh");
    script << "set -euo pipefail\ncolmap_bin=colmap\nsource "
           << Quote(test::SourceRoot() / "scripts" / "colmap_functions.sh") << "\nmerge_models "
           << Quote(dir / "sparse") << " " << Quote(dir / "merged") << " "
           << Quote(dir / "colmap.log") << " " << Quote(dir / "result.txt") << "\n";
  }
  const test::CommandResult run = RunCommand(StrCat("bash ", Quote(dir / "merge.sh")));
  ASSERT_EQ(run.exit_code, 0) << run.output;
  EXPECT_EQ(ReadLines(dir / "result.txt"), std::vector<std::string>{"150 1"});
  const Reconstruction merged = ReadReconstruction(dir / "merged");
  EXPECT_EQ(merged.NumImages(), 150u);
  for (const image_t image_id : reference.ImageIds()) {
    const Image& image = reference.GetImage(image_id);
    const Image* joined = merged.FindImageWithName(image.name);
    if (in_hole(image.name)) {
      EXPECT_EQ(joined, nullptr) << image.name;
      continue;
    }
    ASSERT_NE(joined, nullptr) << image.name;
    EXPECT_LT(
        (ProjectionCenter(joined->cam_from_world) - ProjectionCenter(image.cam_from_world)).norm(),
        0.01)
        << image.name;
    EXPECT_LT(joined->cam_from_world.rotation.angularDistance(image.cam_from_world.rotation),
              0.01 * M_PI / 180.0)
        << image.name;
  }
  // Points seen from both parts' common images are joined, not doubled.
  EXPECT_LE(merged.NumPoints3D(), parts[0].NumPoints3D() + parts[1].NumPoints3D());
  EXPECT_GT(merged.NumPoints3D(), std::max(parts[0].NumPoints3D(), parts[1].NumPoints3D()));
}

// A dataset folder that exists is refused without --overwrite and left as it was.
TEST_F(RegistrationChain, SynthesizeRefusesAnExistingOutput) {
  const uint64_t scene_hash = test::HashFile(Data() / "scene.txt");
  const test::CommandResult result = RunCommand(StrCat(
      Quote(CommandPath("synthesize_inspection")), " --preset test --output_path ", Quote(Data())));
  EXPECT_NE(result.exit_code, 0) << result.output;
  EXPECT_EQ(test::HashFile(Data() / "scene.txt"), scene_hash);
}

TEST_F(RegistrationChain, FramesRegisterNearTheTruth) {
  const Reconstruction truth = ReadReconstruction(Data() / "ground_truth");
  const Reconstruction registered = ReadReconstruction(Dir() / "registered");
  const std::vector<double> errors = PositionErrors(registered, truth, "query/");
  // The reference's own accuracy bounds ours; report it with a failure.
  const std::vector<double> reference_errors =
      PositionErrors(ReadReconstruction(Data() / "reference"), truth, "db");
  // Seen: 80 of 80, median 0.09 mm, worst 0.21 mm; the reference's own
  // median is about 0.1 mm. No frame may be 5 mm off.
  EXPECT_GE(errors.size() * 100, num_query_ * 95) << errors.size() << " of " << num_query_;
  EXPECT_LT(Median(errors), 0.3) << "median error (mm); the reference's own median error is "
                                 << Median(reference_errors) << " mm";
  EXPECT_LT(errors.empty() ? 0.0 : errors.back(), 5.0) << "worst error (mm)";
  std::cout << errors.size() << " of " << num_query_ << " frames registered, median error "
            << Median(errors) << " mm, worst " << (errors.empty() ? -1.0 : errors.back())
            << " mm (reference: median " << Median(reference_errors) << " mm)\n";
}

TEST_F(RegistrationChain, OnATruthPoseReferenceFramesRegisterNearTheTruth) {
  ASSERT_TRUE(truth_chain_ok_) << *Log();
  // colmap wrote the unmatched image without points2D; our output gives it
  // its database keypoints, none linked to a point.
  const Reconstruction reference = ReadReconstruction(Dir() / "truth_reference");
  ASSERT_TRUE(reference.ExistsImage(unmatched_image_id_));
  EXPECT_TRUE(reference.GetImage(unmatched_image_id_).points2D.empty());
  const Reconstruction truth = ReadReconstruction(Data() / "ground_truth");
  const Reconstruction registered = ReadReconstruction(Dir() / "truth_registered");
  ASSERT_TRUE(registered.ExistsImage(unmatched_image_id_));
  const Image& unmatched = registered.GetImage(unmatched_image_id_);
  EXPECT_EQ(unmatched.points2D.size(),
            Database::Open(Data() / "database.db").NumKeypoints(unmatched_image_id_));
  EXPECT_EQ(unmatched.NumPoints3D(), 0u);
  const std::vector<double> errors = PositionErrors(registered, truth, "query/");
  // Seen: 80 of 80, median 0.05 mm, worst 0.18 mm.
  EXPECT_GE(errors.size() * 100, num_query_ * 95) << errors.size() << " of " << num_query_;
  EXPECT_LT(Median(errors), 0.15) << "median error (mm)";
  EXPECT_LT(errors.empty() ? 0.0 : errors.back(), 5.0) << "worst error (mm)";
  std::cout << "truth-pose reference: " << errors.size() << " of " << num_query_
            << " frames registered, median error " << Median(errors) << " mm, worst "
            << (errors.empty() ? -1.0 : errors.back()) << " mm\n";
}

// The paper's whole chain, with the anchors found by the detector instead of
// read from labels: anchor_detect trains on the labels of every 2nd reference
// frame (filled between equal labels, as scripts/benchmark.sh does for the
// test preset) with the query frames as unlabelled frames, for 6 epochs (the
// default's 20 give the same 8 anchors here at three times the cost), then
// predicts 8 anchors; the annotated frames that see the insert point are the
// place images. Seen: 8 of 8 anchors right, 80 of 80 frames, median 0.10 mm.
TEST_F(RegistrationChain, DetectedAnchorsStartTheChain) {
  const fs::path dir = Dir() / "detected";
  fs::create_directories(dir);
  const fs::path script = test::SourceRoot() / "scripts" / "reference_labels.sh";
  ASSERT_TRUE(Run(StrCat("bash ", Quote(script), " ", Quote(Data() / "anchor_labels.txt"),
                         " 2 --fill 1 > ", Quote(dir / "training_labels.txt"))))
      << *Log();
  {
    std::ofstream place(dir / "place_images.txt");
    for (const AnchorLabel& label : ReadAnchorLabels(dir / "training_labels.txt")) {
      if (label.is_anchor) place << label.name << '\n';
    }
  }
  const std::string images = Quote(Data() / "images");
  ASSERT_TRUE(Run(StrCat(Quote(CommandPath("anchor_detect")), " train --image_path ", images,
                         " --annotation_path ", Quote(dir / "training_labels.txt"),
                         " --unlabelled_image_list_path ", Quote(Dir() / "frames.txt"),
                         " --output_path ", Quote(dir / "model.pt"), " --AnchorDetector.epochs 6")))
      << *Log();
  ASSERT_TRUE(Run(StrCat(Quote(CommandPath("anchor_detect")), " predict --image_path ", images,
                         " --model_path ", Quote(dir / "model.pt"), " --image_list_path ",
                         Quote(Dir() / "frames.txt"), " --output_path ", Quote(dir / "anchors"),
                         " --AnchorDetector.num_anchors 8")))
      << *Log();
  // The detected anchors see the insert point (one miss allowed).
  std::set<std::string> labelled;
  for (const AnchorLabel& label : ReadAnchorLabels(Data() / "anchor_labels.txt")) {
    if (label.is_anchor) labelled.insert(label.name);
  }
  const std::vector<std::string> anchors = ReadLines(dir / "anchors" / "anchors.txt");
  ASSERT_EQ(anchors.size(), 8u);
  size_t num_right = 0;
  for (const std::string& name : anchors) num_right += labelled.count(name);
  EXPECT_GE(num_right, 7u);

  test::RegistrationChainPaths paths = ChainPaths(Data() / "reference", "detected/");
  paths.anchor_list = dir / "anchors" / "anchors.txt";
  paths.place_image_list = dir / "place_images.txt";
  ASSERT_TRUE(Run(test::RegistrationChainCommand(paths))) << *Log();
  const std::vector<double> errors =
      PositionErrors(ReadReconstruction(dir / "registered"),
                     ReadReconstruction(Data() / "ground_truth"), "query/");
  EXPECT_GE(errors.size() * 100, num_query_ * 95) << errors.size() << " of " << num_query_;
  EXPECT_LT(Median(errors), 0.3) << "median error (mm)";
  EXPECT_LT(errors.empty() ? 0.0 : errors.back(), 5.0) << "worst error (mm)";
  std::cout << "detected anchors: " << num_right << " of 8 right; " << errors.size() << " of "
            << num_query_ << " frames registered, median error " << Median(errors) << " mm, worst "
            << (errors.empty() ? -1.0 : errors.back()) << " mm\n";
}

TEST_F(RegistrationChain, ReferenceBitIdenticalAndDatabaseUnchanged) {
  EXPECT_EQ(database_hash_before_, database_hash_after_);
  const Reconstruction reference = ReadReconstruction(Data() / "reference");
  test::ExpectReferenceBitIdentical(reference, ReadReconstruction(Dir() / "registered"));
}

TEST_F(RegistrationChain, OutputsAreCompleteAndOpenInColmap) {
  const fs::path out = Dir() / "registered";
  const Reconstruction registered = ReadReconstruction(out);
  size_t num_registered_query = 0;
  for (const image_t id : registered.ImageIds()) {
    num_registered_query += StringStartsWith(registered.GetImage(id).name, "query/") ? 1 : 0;
  }
  size_t num_tum = 0;
  for (const std::string& line : ReadLines(out / "trajectory.txt")) {
    if (!line.empty() && line[0] != '#') ++num_tum;
  }
  EXPECT_EQ(num_tum, num_registered_query);
  const std::vector<std::string> log = ReadLines(out / "registration_log.csv");
  ASSERT_FALSE(log.empty());
  EXPECT_TRUE(StringStartsWith(log[0], "name,registered,how,"));
  EXPECT_EQ(log.size(), num_query_ + 1);
  const test::CommandResult analyzer = test::RunColmap("model_analyzer --path " + Quote(out));
  EXPECT_EQ(analyzer.exit_code, 0) << analyzer.output;
  EXPECT_NE(analyzer.output.find(StrCat("Registered images: ", registered.NumImages())),
            std::string::npos)
      << analyzer.output;
}

// The options anchor_register and sequential_register share: matching,
// pose, triangulation, bundle adjustment and cameras.
std::vector<std::string> SharedOptions() {
  std::vector<std::string> names = {"max_correspondences_per_keypoint"};
  names.insert(names.end(), test::kMatchingOptionNames.begin(), test::kMatchingOptionNames.end());
  names.insert(names.end(), test::kPoseOptionNames.begin(), test::kPoseOptionNames.end());
  for (const char* name :
       {"triangulate", "min_tri_angle_deg", "max_tri_reproj_error_px", "max_link_error_px",
        "link_partner_keypoints", "ba_max_reproj_error_px", "ba_loss_scale_px",
        "ba_video_point_weight", "ba_weight_by_keypoint_scale", "ba_keypoint_sigma_floor",
        "ba_refine_focal_length", "ba_refine_principal_point", "ba_refine_extra_params",
        "num_threads", "intrinsics_from_reference", "refine_intrinsics", "feature_cache_size"}) {
    names.push_back(name);
  }
  return names;
}

TEST(RegistrationCommands, HelpListsEveryOptionWithItsDefault) {
  std::vector<std::string> anchor = SharedOptions();
  for (const char* name :
       {"max_num_candidates", "bundle_adjust", "ba_max_num_iterations", "reject_inconsistent",
        "consistency_max_frame_gap", "consistency_max_rotation_deg",
        "consistency_max_distance_depth_ratio", "consistency_min_support_ratio"}) {
    anchor.push_back(name);
  }
  ExpectHelpLists("anchor_register",
                  {"database_path", "reference_path", "anchor_list_path", "output_path",
                   "place_image_list_path"},
                  WithSection("AnchorRegistration", anchor,
                              {"database_path", "reference_path", "anchor_list_path", "output_path",
                               "place_image_list_path", "overwrite"}));
  std::vector<std::string> sequential = SharedOptions();
  for (const char* name : {"use_spatial_candidates",
                           "num_spatial_neighbors",
                           "spatial_max_angle_deg",
                           "spatial_num_searched",
                           "use_retrieval_candidates",
                           "num_retrieval_candidates",
                           "use_temporal_candidates",
                           "num_temporal_neighbors",
                           "max_temporal_gap",
                           "max_velocity_gap",
                           "max_rotation_change_deg",
                           "rotation_speed_factor",
                           "max_translation_change_depth_ratio",
                           "translation_speed_factor",
                           "rotation_bound_cap_deg",
                           "translation_bound_cap_depth_ratio",
                           "verify_turns_by_tracking",
                           "turn_check_min_num_points",
                           "turn_check_min_inlier_share",
                           "prior_gate_radius_px",
                           "min_gated_inlier_share",
                           "min_num_reference_inliers",
                           "weight_by_point_uncertainty",
                           "held_pose_uses_video_points",
                           "held_pose_from_reference_ransac",
                           "correct_drift_on_reacquisition",
                           "drift_max_reference_share",
                           "max_num_computed_triangulation_pairs",
                           "local_ba_interval",
                           "local_ba_window",
                           "local_ba_max_iterations",
                           "local_ba_max_outside_observations",
                           "local_ba_refines_held_poses",
                           "final_ba",
                           "final_ba_max_iterations",
                           "final_ba_refines_held_poses",
                           "final_ba_refines_anchor_points",
                           "final_ba_refines_reference_points",
                           "triangulate_with_reference",
                           "anchors_yield_to_tracking",
                           "anchor_yield_rotation_deg",
                           "anchor_yield_distance_depth_ratio",
                           "backward_pass",
                           "retry_failed",
                           "retry_delay",
                           "retry_max_near_steps",
                           "sandwich_max_span",
                           "sandwich_across_agreeing_tracks",
                           "sandwich_min_num_inliers",
                           "sandwich_max_translation_change_depth_ratio",
                           "sandwich_max_rotation_change_deg",
                           "retry_weak_frames",
                           "weak_frame_max_inliers",
                           "relocalize",
                           "max_consecutive_failures",
                           "relocalization_min_num_inliers",
                           "bounded_relocalization",
                           "relocalize_pieces",
                           "track_back_after_gaps",
                           "far_tracking_starts_track",
                           "bridge_gaps",
                           "bridge_min_frames",
                           "bridge_window_frames",
                           "bridge_max_side_gap",
                           "bridge_min_end_inliers",
                           "bridge_through_trusted_frames",
                           "bridge_turns",
                           "turn_max_speed_depth_ratio",
                           "turn_max_error_px",
                           "turn_max_mean_error_px",
                           "bridge_min_num_inliers",
                           "relocalization_floor_depth_ratio",
                           "relocalization_speed_factor",
                           "relocalization_rotation_floor_deg",
                           "relocalization_same_place_depth_ratio",
                           "relocalization_min_inlier_ratio",
                           "revise_contradicted_tracks",
                           "revision_min_support_ratio",
                           "revision_must_resolve_contradiction",
                           "drop_contradicted_retries",
                           "drop_contradicted_weak_retries",
                           "checkpoint_interval"}) {
    sequential.push_back(name);
  }
  // Required options and the optional paths (empty default, explained in the help).
  ExpectHelpLists(
      "sequential_register",
      {"database_path", "input_path", "output_path", "image_list_path", "retrieval_list_path"},
      WithSection(
          "SequentialRegistration", sequential,
          {"database_path", "input_path", "output_path", "image_list_path", "retrieval_list_path",
           "overwrite", "resume", "write_computed_matches", "write_matches_to_database"}));
  // A wrong value fails, naming the option and the rule it breaks.
  test::ExpectOptionRefused("sequential_register",
                            "--database_path x --input_path y --output_path z "
                            "--SequentialRegistration.local_ba_window 0",
                            "--SequentialRegistration.local_ba_window must be >= 1, got 0");
  // A nested option is named by its key too.
  test::ExpectOptionRefused("sequential_register",
                            "--database_path x --input_path y --output_path z "
                            "--SequentialRegistration.guided_max_ratio 1.5",
                            "--SequentialRegistration.guided_max_ratio must be <= 1.0, got 1.5");
}

}  // namespace
}  // namespace anchorloc
