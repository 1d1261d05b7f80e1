// Checks on models shared by the test suites.
#pragma once

#include <algorithm>
#include <cstring>
#include <functional>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "geometry/rigid3.h"
#include "scene/reconstruction.h"
#include "util/string.h"

namespace anchorloc::test {

// Camera-centre distances to the truth of the images of `model` whose name
// starts with `prefix` (and that `truth` holds under the name `truth_name`
// gives, by default their own), ascending.
inline std::vector<double> PositionErrors(
    const Reconstruction& model, const Reconstruction& truth, const std::string& prefix,
    const std::function<std::string(const std::string&)>& truth_name = {}) {
  std::vector<double> errors;
  for (const image_t id : model.ImageIds()) {
    const Image& image = model.GetImage(id);
    if (!StringStartsWith(image.name, prefix)) continue;
    const Image* true_image =
        truth.FindImageWithName(truth_name ? truth_name(image.name) : image.name);
    if (true_image == nullptr) continue;
    errors.push_back(
        (ProjectionCenter(image.cam_from_world) - ProjectionCenter(true_image->cam_from_world))
            .norm());
  }
  std::sort(errors.begin(), errors.end());
  return errors;
}

// The middle one of sorted values, -1 if there is none.
inline double Median(const std::vector<double>& values) {
  return values.empty() ? -1.0 : values[values.size() / 2];
}

inline bool SameBits(double a, double b) { return std::memcmp(&a, &b, sizeof(double)) == 0; }

// Every reference pose, camera and point of `before` is bit-identical in `after`.
inline void ExpectReferenceBitIdentical(const Reconstruction& before, const Reconstruction& after) {
  for (const camera_t id : before.CameraIds()) {
    const Camera& a = before.GetCamera(id);
    const Camera& b = after.GetCamera(id);
    ASSERT_EQ(a.params.size(), b.params.size());
    for (size_t i = 0; i < a.params.size(); ++i) EXPECT_TRUE(SameBits(a.params[i], b.params[i]));
  }
  size_t num_differing = 0;
  for (const image_t id : before.ImageIds()) {
    ASSERT_TRUE(after.ExistsImage(id)) << "reference image " << id << " was removed";
    const Rigid3d& a = before.GetImage(id).cam_from_world;
    const Rigid3d& b = after.GetImage(id).cam_from_world;
    for (int k = 0; k < 4; ++k) {
      num_differing += SameBits(a.rotation.coeffs()[k], b.rotation.coeffs()[k]) ? 0 : 1;
    }
    for (int k = 0; k < 3; ++k)
      num_differing += SameBits(a.translation[k], b.translation[k]) ? 0 : 1;
  }
  for (const point3D_t id : before.Point3DIds()) {
    ASSERT_TRUE(after.ExistsPoint3D(id)) << "reference point " << id << " was deleted";
    const Point3D& a = before.GetPoint3D(id);
    const Point3D& b = after.GetPoint3D(id);
    for (int k = 0; k < 3; ++k) num_differing += SameBits(a.xyz[k], b.xyz[k]) ? 0 : 1;
    num_differing += a.color == b.color && SameBits(a.error, b.error) ? 0 : 1;
  }
  EXPECT_EQ(num_differing, 0u);
}

}  // namespace anchorloc::test
