// TEMPORARY local measurement, not committed.
#include <algorithm>
#include <iostream>
#include <gtest/gtest.h>
#include "sfm/anchor_registration.h"
#include "sfm/ring_scene.h"
#include "sfm/sequential_registration.h"
#include "support/test_support.h"
#include "util/timer.h"
namespace anchorloc {
TEST(Throughput, Ring) {
  test::RingSceneOptions o;
  o.num_pattern_points = 3000;
  o.num_query = 60;
  o.query_step_deg = 1.0;
  o.num_true_retrieval = 10;
  o.num_wrong_retrieval = 6;
  o.num_reference_per_pass = 240;
  Timer t;
  test::RingScene scene = test::MakeRingScene(o);
  test::TempDir dir("throughput");
  test::WriteRingDatabase(scene, dir / "database.db");
  std::cout << "scene " << t.ElapsedSeconds() << " s, keypoints/frame " << scene.keypoints[scene.query_ids[0]].size() << "\n";
  const Database database = Database::Open(dir / "database.db");
  Reconstruction model = scene.reference;
  AnchorSpec anchor{scene.query_names[0], {}};
  RegisterAnchors(database, {anchor}, AnchorRegistrationOptions(), &model);
  SequentialRegistrationOptions options;
  t.Restart();
  const auto summary = RegisterSequence(database, scene.query_names, options, &model);
  std::cout << "registered " << summary.num_registered << " in " << summary.registration_time_s << " s = " << scene.query_names.size() / summary.registration_time_s << " fps; final BA " << summary.final_ba_time_s << " s\n";
  std::vector<double> first, last;
  for (size_t i = 0; i < summary.frames.size(); ++i) {
    if (i < 24) first.push_back(summary.frames[i].time_ms);
    if (i >= summary.frames.size() - 24) last.push_back(summary.frames[i].time_ms);
  }
  auto mean = [](std::vector<double> v) { double s = 0; for (double x : v) s += x; return s / v.size(); };
  std::cout << "first 10% mean ms " << mean(first) << ", last 10% " << mean(last) << "\n";
}
}
