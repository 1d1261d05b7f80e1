// Renders the synthetic test scene (lib/synthetic/test_scene.h) for
// scripts/benchmark_matching.sh; not a test.
//
// Usage: features_render_test_scene <output_dir> [num_frames=2] [width=1280] [height=960]
#include <iostream>
#include <string>

#include "synthetic/test_scene.h"

int main(int argc, char** argv) {
  if (argc < 2) {
    std::cerr << "usage: " << argv[0] << " <output_dir> [num_frames] [width] [height]\n";
    return 2;
  }
  try {
    anchorloc::TestSceneOptions options;
    options.num_frames = argc > 2 ? std::stoi(argv[2]) : 2;
    options.width = argc > 3 ? std::stoi(argv[3]) : 1280;
    options.height = argc > 4 ? std::stoi(argv[4]) : 960;
    anchorloc::RenderTestScene(options, argv[1]);
  } catch (const std::exception& error) {
    std::cerr << "ERROR: " << error.what() << "\n";
    return 1;
  }
  return 0;
}
