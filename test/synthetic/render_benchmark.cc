// Rendering speed of the inspection scene: renders frames of a preset's
// query pass (motion blur, supersampling, noise: everything the dataset
// uses) and prints frames per second, wall clock and per CPU second.
// Usage: render_benchmark [--preset test] [--num_frames 200] [--num_threads 2]
//                         [--width W --height H]
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <string>

#include "synthetic/inspection_dataset.h"
#include "util/timer.h"

namespace {

double ProcessCpuSeconds() {
  timespec time{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &time);
  return time.tv_sec + 1e-9 * time.tv_nsec;
}

}  // namespace

int main(int argc, char** argv) {
  std::string preset = "test";
  int num_frames = 200;
  int num_threads = 2;
  int width = 0, height = 0;
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string flag = argv[i];
    if (flag == "--preset") {
      preset = argv[i + 1];
    } else if (flag == "--num_frames") {
      num_frames = std::atoi(argv[i + 1]);
    } else if (flag == "--num_threads") {
      num_threads = std::atoi(argv[i + 1]);
    } else if (flag == "--width") {
      width = std::atoi(argv[i + 1]);
    } else if (flag == "--height") {
      height = std::atoi(argv[i + 1]);
    } else {
      std::fprintf(stderr, "unknown option %s\n", argv[i]);
      return EXIT_FAILURE;
    }
  }
  anchorloc::InspectionDatasetOptions options = anchorloc::InspectionPreset(preset);
  if (width > 0) options.width = width;
  if (height > 0) options.height = height;
  options.query.num_frames = num_frames;
  options.render.num_threads = num_threads;
  anchorloc::Timer timer;
  const anchorloc::InspectionDataset dataset = anchorloc::MakeInspectionDataset(options);
  std::printf("scene built (textures baked) in %.2f s\n", timer.ElapsedSeconds());
  const anchorloc::Renderer renderer(dataset.combustor.scene, dataset.cameras[2],
                                     dataset.render_options[2]);
  const auto& frames = dataset.passes[2];
  timer.Restart();
  const double cpu_start = ProcessCpuSeconds();
  uint64_t checksum = 0;
  for (size_t k = 0; k < frames.size(); ++k) {
    const anchorloc::Bitmap bitmap = frames[k].exposure_cam_from_world.empty()
                                         ? renderer.Render(frames[k].cam_from_world, k)
                                         : renderer.Render(frames[k].exposure_cam_from_world, k);
    checksum += bitmap.data[bitmap.data.size() / 2];
  }
  const double wall = timer.ElapsedSeconds();
  const double cpu = ProcessCpuSeconds() - cpu_start;
  const int samples = options.render.supersampling * options.render.supersampling;
  std::printf("preset %s, %dx%d, %d rays/pixel, %d exposure poses, %d threads, %zu frames\n",
              preset.c_str(), options.width, options.height, samples,
              options.query.exposure_samples, num_threads, frames.size());
  std::printf("wall: %.2f s, %.1f frames/s\n", wall, frames.size() / wall);
  std::printf(
      "cpu:  %.2f s, %.1f frames per CPU second (x %d threads = %.1f frames/s on "
      "idle cores)\n",
      cpu, frames.size() / cpu, num_threads, num_threads * frames.size() / cpu);
  std::printf("checksum %llu\n", static_cast<unsigned long long>(checksum));
  return EXIT_SUCCESS;
}
