// Checks on models shared by the test suites.
#pragma once

#include <cstring>

#include <gtest/gtest.h>

#include "scene/reconstruction.h"

namespace anchorloc::test {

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
