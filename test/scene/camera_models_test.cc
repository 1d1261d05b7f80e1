#include "scene/camera_models.h"

#include <algorithm>
#include <cmath>
#include <random>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <Eigen/Core>

#include "scene/camera_models_impl.h"
#include "util/error.h"

namespace anchorloc {
namespace {

// Pixel round trips must agree to this many pixels.
constexpr double kPixelTolerance = 1e-9;
// Normalized-coordinate round trips (unitless, ~1e-9 px at f = 1000).
constexpr double kNormalizedTolerance = 1e-12;
// Closed-form projections written out in this test vs the model structs.
constexpr double kFormulaTolerance = 1e-9;  // pixels

// A model with realistic parameters and its image size.
struct ModelCase {
  CameraModelId model_id;
  std::vector<double> params;
  int width;
  int height;
};

std::vector<ModelCase> RealisticCases() {
  return {
      {CameraModelId::kSimplePinhole, {1200, 960, 540}, 1920, 1080},
      {CameraModelId::kPinhole, {1210, 1190, 955, 545}, 1920, 1080},
      {CameraModelId::kSimpleRadial, {1200, 960, 540, -0.08}, 1920, 1080},
      {CameraModelId::kRadial, {1200, 960, 540, -0.1, 0.02}, 1920, 1080},
      {CameraModelId::kOpenCV, {1210, 1190, 955, 545, -0.12, 0.03, 0.001, -0.0005}, 1920, 1080},
      {CameraModelId::kOpenCVFisheye, {600, 605, 641, 478, 0.05, -0.01, 0.002, -0.0005}, 1280, 960},
      {CameraModelId::kFullOpenCV,
       {1210, 1190, 955, 545, -0.2, 0.05, 0.001, -0.0005, 0.001, 0.05, 0.01, 0.001},
       1920,
       1080},
      {CameraModelId::kSimpleRadialFisheye, {600, 640, 480, 0.02}, 1280, 960},
      {CameraModelId::kRadialFisheye, {600, 640, 480, 0.03, -0.005}, 1280, 960},
  };
}

std::string CaseName(const ModelCase& c) { return CameraModelName(c.model_id); }

TEST(CameraModels, IdsNamesAndParamCountsMatchColmap38) {
  struct Expected {
    int id;
    const char* name;
    size_t num_params;
    const char* params_info;
    bool supported;
  };
  // From COLMAP 3.8 src/base/camera_models.h.
  const std::vector<Expected> expected = {
      {0, "SIMPLE_PINHOLE", 3, "f, cx, cy", true},
      {1, "PINHOLE", 4, "fx, fy, cx, cy", true},
      {2, "SIMPLE_RADIAL", 4, "f, cx, cy, k", true},
      {3, "RADIAL", 5, "f, cx, cy, k1, k2", true},
      {4, "OPENCV", 8, "fx, fy, cx, cy, k1, k2, p1, p2", true},
      {5, "OPENCV_FISHEYE", 8, "fx, fy, cx, cy, k1, k2, k3, k4", true},
      {6, "FULL_OPENCV", 12, "fx, fy, cx, cy, k1, k2, p1, p2, k3, k4, k5, k6", true},
      {7, "FOV", 5, "fx, fy, cx, cy, omega", false},
      {8, "SIMPLE_RADIAL_FISHEYE", 4, "f, cx, cy, k", true},
      {9, "RADIAL_FISHEYE", 5, "f, cx, cy, k1, k2", true},
      {10, "THIN_PRISM_FISHEYE", 12, "fx, fy, cx, cy, k1, k2, p1, p2, k3, k4, sx1, sy1", false},
  };
  for (const Expected& e : expected) {
    const auto model_id = static_cast<CameraModelId>(e.id);
    EXPECT_EQ(CameraModelName(model_id), e.name);
    EXPECT_EQ(CameraModelNumParams(model_id), e.num_params) << e.name;
    EXPECT_EQ(CameraModelParamsInfo(model_id), e.params_info);
    EXPECT_EQ(IsSupportedCameraModel(e.id), e.supported) << e.name;
    EXPECT_TRUE(IsKnownCameraModel(e.id));
    const size_t num_indexed = CameraModelFocalLengthIdxs(model_id).size() +
                               CameraModelPrincipalPointIdxs(model_id).size() +
                               CameraModelExtraParamsIdxs(model_id).size();
    EXPECT_EQ(num_indexed, e.num_params) << e.name;
    if (e.supported) {
      EXPECT_EQ(static_cast<int>(CameraModelFromId(e.id)), e.id);
      EXPECT_EQ(CameraModelFromName(e.name), model_id);
      const size_t struct_num_params =
          VisitCameraModel(model_id, [](auto model) { return decltype(model)::kNumParams; });
      EXPECT_EQ(struct_num_params, e.num_params);
      const CameraModelId struct_id =
          VisitCameraModel(model_id, [](auto model) { return decltype(model)::kModelId; });
      EXPECT_EQ(struct_id, model_id);
    }
  }
  EXPECT_FALSE(IsKnownCameraModel(-1));
  EXPECT_FALSE(IsKnownCameraModel(11));
}

// Expects fn to throw anchorloc::Error whose message contains every needle.
template <typename Fn>
void ExpectErrorContaining(Fn fn, const std::vector<std::string>& needles) {
  try {
    fn();
    ADD_FAILURE() << "no exception; expected one containing " << needles[0];
  } catch (const Error& error) {
    for (const std::string& needle : needles) {
      EXPECT_NE(std::string(error.what()).find(needle), std::string::npos)
          << "message \"" << error.what() << "\" lacks \"" << needle << "\"";
    }
  }
}

TEST(CameraModels, UnsupportedAndUnknownIdsThrowNamingTheId) {
  ExpectErrorContaining([] { CameraModelFromId(7); }, {"7", "FOV", "not supported"});
  ExpectErrorContaining([] { CameraModelFromId(10); },
                        {"10", "THIN_PRISM_FISHEYE", "not supported"});
  ExpectErrorContaining([] { CameraModelFromId(11); }, {"11", "not supported"});
  ExpectErrorContaining([] { CameraModelFromId(-1); }, {"-1", "not supported"});
  ExpectErrorContaining([] { CameraModelFromId(4242); }, {"4242"});
  ExpectErrorContaining([] { CameraModelFromName("FOV"); }, {"FOV", "not supported"});
  ExpectErrorContaining([] { CameraModelFromName("FISHEYE_PINHOLE"); },
                        {"FISHEYE_PINHOLE", "unknown"});
  ExpectErrorContaining([] { CameraModelNumParams(static_cast<CameraModelId>(12)); }, {"12"});
  ExpectErrorContaining(
      [] {
        VisitCameraModel(CameraModelId::kThinPrismFisheye,
                         [](auto model) { return decltype(model)::kNumParams; });
      },
      {"10", "THIN_PRISM_FISHEYE", "not supported"});
}

TEST(CameraModels, InitializeParamsAsColmap) {
  EXPECT_EQ(CameraModelInitializeParams(CameraModelId::kSimpleRadial, 1000, 640, 481),
            (std::vector<double>{1000, 320, 240.5, 0}));
  EXPECT_EQ(CameraModelInitializeParams(CameraModelId::kOpenCV, 800, 100, 50),
            (std::vector<double>{800, 800, 50, 25, 0, 0, 0, 0}));
  EXPECT_EQ(CameraModelInitializeParams(CameraModelId::kFOV, 800, 100, 50),
            (std::vector<double>{800, 800, 50, 25, 1e-2}));
}

// The distortion equations written out independently, for one point.
Eigen::Vector2d ClosedFormPixel(const ModelCase& c, double u, double v) {
  const std::vector<double>& p = c.params;
  const double r2 = u * u + v * v;
  const double r = std::sqrt(r2);
  const double theta = std::atan(r);
  const double t2 = theta * theta;
  switch (c.model_id) {
    case CameraModelId::kSimplePinhole: return {p[0] * u + p[1], p[0] * v + p[2]};
    case CameraModelId::kPinhole: return {p[0] * u + p[2], p[1] * v + p[3]};
    case CameraModelId::kSimpleRadial:
      return {p[0] * u * (1 + p[3] * r2) + p[1], p[0] * v * (1 + p[3] * r2) + p[2]};
    case CameraModelId::kRadial: {
      const double s = 1 + p[3] * r2 + p[4] * r2 * r2;
      return {p[0] * u * s + p[1], p[0] * v * s + p[2]};
    }
    case CameraModelId::kOpenCV: {
      const double s = 1 + p[4] * r2 + p[5] * r2 * r2;
      const double ud = u * s + 2 * p[6] * u * v + p[7] * (r2 + 2 * u * u);
      const double vd = v * s + 2 * p[7] * u * v + p[6] * (r2 + 2 * v * v);
      return {p[0] * ud + p[2], p[1] * vd + p[3]};
    }
    case CameraModelId::kFullOpenCV: {
      const double s = (1 + p[4] * r2 + p[5] * r2 * r2 + p[8] * r2 * r2 * r2) /
                       (1 + p[9] * r2 + p[10] * r2 * r2 + p[11] * r2 * r2 * r2);
      const double ud = u * s + 2 * p[6] * u * v + p[7] * (r2 + 2 * u * u);
      const double vd = v * s + 2 * p[7] * u * v + p[6] * (r2 + 2 * v * v);
      return {p[0] * ud + p[2], p[1] * vd + p[3]};
    }
    case CameraModelId::kOpenCVFisheye: {
      const double td =
          theta * (1 + p[4] * t2 + p[5] * t2 * t2 + p[6] * t2 * t2 * t2 + p[7] * t2 * t2 * t2 * t2);
      return {p[0] * u * td / r + p[2], p[1] * v * td / r + p[3]};
    }
    case CameraModelId::kSimpleRadialFisheye: {
      const double td = theta * (1 + p[3] * t2);
      return {p[0] * u * td / r + p[1], p[0] * v * td / r + p[2]};
    }
    case CameraModelId::kRadialFisheye: {
      const double td = theta * (1 + p[3] * t2 + p[4] * t2 * t2);
      return {p[0] * u * td / r + p[1], p[0] * v * td / r + p[2]};
    }
    default: ADD_FAILURE() << "no closed form"; return {0, 0};
  }
}

TEST(CameraModels, ProjectionMatchesColmapEquations) {
  for (const ModelCase& c : RealisticCases()) {
    for (const Eigen::Vector3d& point :
         {Eigen::Vector3d(0.3, -0.2, 1.0), Eigen::Vector3d(-1.2, 0.9, 2.5),
          Eigen::Vector3d(2.0, 1.5, 4.0)}) {
      double x = 0, y = 0;
      VisitCameraModel(c.model_id, [&](auto model) {
        decltype(model)::ImgFromCam(c.params.data(), point.x(), point.y(), point.z(), &x, &y);
      });
      const Eigen::Vector2d expected =
          ClosedFormPixel(c, point.x() / point.z(), point.y() / point.z());
      EXPECT_NEAR(x, expected.x(), kFormulaTolerance) << CaseName(c);
      EXPECT_NEAR(y, expected.y(), kFormulaTolerance) << CaseName(c);
    }
  }
}

TEST(CameraModels, PixelRoundTripOverWholeImage) {
  constexpr int kGridStep = 16;  // pixels; the last row and column included.
  for (const ModelCase& c : RealisticCases()) {
    double max_error = 0;
    for (int row = 0; row <= c.height; row += kGridStep) {
      for (int col = 0; col <= c.width; col += kGridStep) {
        const double px = std::min(col, c.width);
        const double py = std::min(row, c.height);
        double u = 0, v = 0, x = 0, y = 0;
        VisitCameraModel(c.model_id, [&](auto model) {
          using Model = decltype(model);
          Model::CamFromImg(c.params.data(), px, py, &u, &v);
          Model::ImgFromCam(c.params.data(), u, v, 1.0, &x, &y);
        });
        max_error = std::max({max_error, std::abs(x - px), std::abs(y - py)});
      }
    }
    EXPECT_LT(max_error, kPixelTolerance) << CaseName(c);
  }
}

TEST(CameraModels, CameraPointToPixelToNormalizedRay) {
  std::mt19937 rng(20230801);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  std::uniform_real_distribution<double> depth(0.5, 30.0);
  constexpr int kNumPoints = 2000;
  for (const ModelCase& c : RealisticCases()) {
    // Normalized extent that stays inside the image for these parameters.
    const double mean_f = VisitCameraModel(c.model_id, [&](auto model) {
      using Model = decltype(model);
      double sum = 0;
      for (size_t idx : Model::kFocalLengthIdxs) sum += c.params[idx];
      return sum / Model::kFocalLengthIdxs.size();
    });
    const double half_u = 0.9 * c.width / 2 / mean_f;
    const double half_v = 0.9 * c.height / 2 / mean_f;
    double max_error = 0;
    for (int i = 0; i < kNumPoints; ++i) {
      const double z = depth(rng);
      const Eigen::Vector3d point(unit(rng) * half_u * z, unit(rng) * half_v * z, z);
      double x = 0, y = 0, u = 0, v = 0;
      VisitCameraModel(c.model_id, [&](auto model) {
        using Model = decltype(model);
        Model::ImgFromCam(c.params.data(), point.x(), point.y(), point.z(), &x, &y);
        Model::CamFromImg(c.params.data(), x, y, &u, &v);
      });
      max_error = std::max({max_error, std::abs(u - point.x() / z), std::abs(v - point.y() / z)});
    }
    EXPECT_LT(max_error, kNormalizedTolerance) << CaseName(c);
  }
}

TEST(CameraModels, ZeroDistortionEqualsPinhole) {
  for (const ModelCase& c : RealisticCases()) {
    std::vector<double> params = c.params;
    for (size_t idx : CameraModelExtraParamsIdxs(c.model_id)) params[idx] = 0;
    const std::vector<size_t>& f = CameraModelFocalLengthIdxs(c.model_id);
    const std::vector<size_t>& pp = CameraModelPrincipalPointIdxs(c.model_id);
    const double u = 0.31, v = -0.17;
    double x = 0, y = 0;
    VisitCameraModel(c.model_id, [&](auto model) {
      decltype(model)::ImgFromCam(params.data(), u, v, 1.0, &x, &y);
    });
    const double perspective_x = params[f.front()] * u + params[pp[0]];
    const double perspective_y = params[f.back()] * v + params[pp[1]];
    const bool fisheye = c.model_id == CameraModelId::kOpenCVFisheye ||
                         c.model_id == CameraModelId::kSimpleRadialFisheye ||
                         c.model_id == CameraModelId::kRadialFisheye;
    if (fisheye) {
      // Equidistant: radius f * atan(r), strictly inside the pinhole radius.
      const double r = std::hypot(u, v);
      EXPECT_NEAR(x, params[f.front()] * u * std::atan(r) / r + params[pp[0]], kFormulaTolerance);
      EXPECT_LT(std::abs(x - params[pp[0]]), std::abs(perspective_x - params[pp[0]]));
    } else {
      EXPECT_NEAR(x, perspective_x, kFormulaTolerance) << CaseName(c);
      EXPECT_NEAR(y, perspective_y, kFormulaTolerance) << CaseName(c);
    }
  }
}

TEST(CameraModels, PrincipalPointMapsToOpticalAxis) {
  for (const ModelCase& c : RealisticCases()) {
    const std::vector<size_t>& pp = CameraModelPrincipalPointIdxs(c.model_id);
    double u = 1, v = 1;
    VisitCameraModel(c.model_id, [&](auto model) {
      decltype(model)::CamFromImg(c.params.data(), c.params[pp[0]], c.params[pp[1]], &u, &v);
    });
    EXPECT_NEAR(u, 0.0, kNormalizedTolerance) << CaseName(c);
    EXPECT_NEAR(v, 0.0, kNormalizedTolerance) << CaseName(c);
  }
}

}  // namespace
}  // namespace anchorloc
