// Checks the ring-scene registration tests share: position errors against
// the truth, and a run resumed from a checkpoint ending as the uninterrupted
// one (with the reference bit-identical, support/reconstruction_checks.h).
#pragma once

#include <algorithm>
#include <filesystem>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "sfm/motion_model.h"
#include "sfm/registration_checkpoint.h"
#include "sfm/ring_scene.h"
#include "sfm/sequential_registration.h"
#include "support/reconstruction_checks.h"

namespace anchorloc::test {

struct Errors {
  size_t num_registered = 0;
  double median = 0.0;  // mm
  double max = 0.0;     // mm
};

// Camera-centre errors of the named frames `model` has, against the truth.
inline Errors PositionErrors(const RingScene& scene, const Reconstruction& model,
                             const std::vector<std::string>& names) {
  std::vector<double> errors;
  for (const std::string& name : names) {
    const Image* image = model.FindImageWithName(name);
    if (image == nullptr) continue;
    errors.push_back(CenterDistance(image->cam_from_world, scene.truth.at(name)));
  }
  Errors result;
  result.num_registered = errors.size();
  if (errors.empty()) return result;
  std::sort(errors.begin(), errors.end());
  result.median = errors[errors.size() / 2];
  result.max = errors.back();
  return result;
}

// Registers `names` twice from *model (the anchors registered): once
// uninterrupted, writing its `checkpoint_number`-th checkpoint to
// CHECKPOINT_DIR (as an interrupted run would leave it), then resumed from
// that folder. Expects the same outcome for every frame, poses within 1e-6 mm
// (the model round-trips exactly; only ids of deleted points may differ) and
// the reference bit-identical. *model becomes the uninterrupted run's result;
// returns that run's summary.
inline SequentialRegistrationSummary ExpectResumeEndsAsUninterrupted(
    const Database& database, const RingScene& scene, const std::vector<std::string>& names,
    const SequentialRegistrationOptions& options, Reconstruction* model, int checkpoint_number,
    const std::filesystem::path& checkpoint_dir) {
  Reconstruction& uninterrupted = *model;
  int num_checkpoints = 0;
  SequentialRegistrationHooks hooks;
  hooks.checkpoint = [&](const Reconstruction& current, const RegistrationState& state) {
    if (++num_checkpoints == checkpoint_number) WriteCheckpoint(current, state, checkpoint_dir);
  };
  const SequentialRegistrationSummary full =
      RegisterSequence(database, names, options, &uninterrupted, {}, hooks);
  EXPECT_GT(num_checkpoints, checkpoint_number) << "the run ended at the checkpoint";

  Reconstruction resumed_model;
  const RegistrationState state = ReadCheckpoint(checkpoint_dir, &resumed_model);
  SequentialRegistrationHooks resume;
  resume.resume = &state;
  const SequentialRegistrationSummary resumed =
      RegisterSequence(database, names, options, &resumed_model, {}, resume);
  EXPECT_EQ(resumed.num_registered, full.num_registered);
  EXPECT_EQ(resumed.frames.size(), full.frames.size());
  for (size_t i = 0; i < std::min(full.frames.size(), resumed.frames.size()); ++i) {
    EXPECT_EQ(resumed.frames[i].registered, full.frames[i].registered) << i;
    EXPECT_EQ(resumed.frames[i].method, full.frames[i].method) << i;
    EXPECT_EQ(resumed.frames[i].anchor_check, full.frames[i].anchor_check) << i;
    EXPECT_EQ(resumed.frames[i].num_inliers, full.frames[i].num_inliers) << i;
    if (!full.frames[i].registered) continue;
    EXPECT_LT(CenterDistance(resumed_model.GetImage(full.frames[i].image_id).cam_from_world,
                             uninterrupted.GetImage(full.frames[i].image_id).cam_from_world),
              1e-6)
        << i;
  }
  ExpectReferenceBitIdentical(scene.reference, resumed_model);
  return full;
}

}  // namespace anchorloc::test
