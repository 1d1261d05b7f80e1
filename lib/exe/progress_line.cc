#include "exe/progress_line.h"

#include <cstdio>

namespace anchorloc {

void ProgressLine::Update(const RegistrationProgress& progress) {
  const bool last = progress.num_done >= progress.num_frames;
  if (!last && printed_ && since_print_.ElapsedSeconds() < 0.5) return;
  since_print_.Restart();
  printed_ = true;
  const double rate = progress.elapsed_s > 0 ? progress.num_done / progress.elapsed_s : 0.0;
  const double eta = rate > 0 ? (progress.num_frames - progress.num_done) / rate : 0.0;
  // Registered counts the anchors ahead of the pass too, so its share is of
  // all frames, not of those done.
  std::fprintf(
      stderr,
      "\r%s: %zu/%zu frames done, %zu registered (%.1f%% of all), %.1f frames/s, "
      "ETA %.0f s   ",
      command_.c_str(), progress.num_done, progress.num_frames, progress.num_registered,
      progress.num_frames > 0 ? 100.0 * progress.num_registered / progress.num_frames : 0.0, rate,
      eta);
  if (last) std::fprintf(stderr, "\n");
  std::fflush(stderr);
}

}  // namespace anchorloc
