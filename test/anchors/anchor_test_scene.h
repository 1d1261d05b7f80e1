// A tiny rendered anchor data set for the tests: the textured box of
// synthetic/test_scene.h with a large bullseye "insert port" on its left wall,
// seen from random eyes and headings; a frame is an anchor when the port
// centre is visible well inside the image, and "other" when it is far
// outside (in-between frames are not generated).
#pragma once

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include "anchors/image_preprocessing.h"
#include "image/png_io.h"
#include "synthetic/test_scene.h"
#include "synthetic/trajectory.h"

namespace anchorloc::test {

struct AnchorTestFrame {
  std::string name;
  bool is_anchor = false;
  Bitmap bitmap;
};

// `num_frames` frames, about half anchors, width x height pixels; `seed`
// draws the eyes and headings (the scene itself is fixed).
inline std::vector<AnchorTestFrame> RenderAnchorTestFrames(int num_frames, uint64_t seed,
                                                           int width = 64, int height = 48) {
  TestSceneOptions scene_options;
  scene_options.num_frames = 1;
  scene_options.width = width;
  scene_options.height = height;
  TestScene test = MakeTestScene(scene_options);
  // The port: concentric rings on a plate just in front of the left wall (x = -300).
  const Eigen::Vector3d port_center(-299.0, -40.0, 150.0);
  std::vector<DiscDecal> rings;
  const double kRadii[] = {60.0, 48.0, 36.0, 24.0, 12.0};
  for (int k = 0; k < 5; ++k)
    rings.push_back({Eigen::Vector2d::Zero(), kRadii[k], k % 2 ? 0.03 : 0.97});
  const int port_index = test.scene.AddSurface(std::make_shared<RectangleSurface>(
      SurfaceFrame::FromNormal(port_center, Eigen::Vector3d::UnitX(), Eigen::Vector3d::UnitY()),
      70.0, 70.0,
      std::make_shared<DiscDecalTexture>(std::make_shared<ConstantTexture>(0.5), rings)));
  test.render_options.num_threads = 1;
  const Renderer renderer(test.scene, test.camera, test.render_options);

  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  std::vector<AnchorTestFrame> frames;
  int attempts = 0;
  while (static_cast<int>(frames.size()) < num_frames && attempts++ < 100 * num_frames) {
    const bool want_anchor = frames.size() % 2 == 0;
    const Eigen::Vector3d eye(-80.0 + 180.0 * unit(rng), -150.0 + 150.0 * unit(rng),
                              110.0 + 80.0 * unit(rng));
    // Headings: towards the port +-25 degrees, or anywhere else.
    const Eigen::Vector3d to_port = port_center - eye;
    const double port_heading = std::atan2(to_port.y(), to_port.x());
    const double heading = want_anchor ? port_heading + (unit(rng) - 0.5) * 0.87
                                       : port_heading + 0.9 + unit(rng) * (2.0 * M_PI - 1.8);
    const double pitch = (unit(rng) - 0.5) * 0.4;
    const Eigen::Vector3d direction(std::cos(heading) * std::cos(pitch),
                                    std::sin(heading) * std::cos(pitch), std::sin(pitch));
    const Rigid3d cam_from_world = LookAt(eye, eye + direction, Eigen::Vector3d::UnitZ());
    const Eigen::Vector3d port_in_cam = cam_from_world * port_center;
    bool inside = false;
    bool far_outside = true;
    if (port_in_cam.z() > 1.0) {
      const Eigen::Vector2d pixel = test.camera.ImgFromCam(port_in_cam);
      const double mx = (pixel.x() - 0.5 * width) / (0.5 * width);
      const double my = (pixel.y() - 0.5 * height) / (0.5 * height);
      inside = std::abs(mx) < 0.7 && std::abs(my) < 0.7;
      far_outside = std::abs(mx) > 1.6 || std::abs(my) > 1.6;
      if (inside) {
        // Unoccluded: the ray to the port centre hits the port first.
        Ray ray;
        ray.origin = eye;
        ray.direction = to_port.normalized();
        const auto hit = test.scene.Intersect(ray);
        inside = hit && hit->surface_index == port_index;
      }
    }
    if ((want_anchor && !inside) || (!want_anchor && !far_outside)) continue;
    AnchorTestFrame frame;
    char name[32];
    std::snprintf(name, sizeof(name), "frame_%04d.png", static_cast<int>(frames.size()));
    frame.name = name;
    frame.is_anchor = want_anchor;
    frame.bitmap = renderer.Render(cam_from_world, frames.size());
    frames.push_back(std::move(frame));
  }
  return frames;
}

inline std::vector<GreyImage> GreyImages(const std::vector<AnchorTestFrame>& frames) {
  std::vector<GreyImage> images;
  for (const AnchorTestFrame& frame : frames) images.push_back(ToGrey(frame.bitmap));
  return images;
}

inline std::vector<bool> Labels(const std::vector<AnchorTestFrame>& frames) {
  std::vector<bool> labels;
  for (const AnchorTestFrame& frame : frames) labels.push_back(frame.is_anchor);
  return labels;
}

// Writes <dir>/<subdir>/<name> PNGs and appends "subdir/name 0|1" lines to `labels`.
inline void WriteAnchorTestFrames(const std::vector<AnchorTestFrame>& frames,
                                  const std::filesystem::path& dir, const std::string& subdir,
                                  std::ofstream* labels) {
  std::filesystem::create_directories(dir / subdir);
  for (const AnchorTestFrame& frame : frames) {
    WritePng(frame.bitmap, dir / subdir / frame.name);
    if (labels) *labels << subdir << '/' << frame.name << ' ' << (frame.is_anchor ? 1 : 0) << '\n';
  }
}

}  // namespace anchorloc::test
