// Frames handed over as they arrive, for live localization: a thread reads a
// FrameSource ahead of its consumer and stamps each frame with the time it
// arrived, released at a camera's rate where the frames are all there
// already (a file, a full folder).
#pragma once

#include <condition_variable>
#include <deque>
#include <exception>
#include <memory>
#include <mutex>
#include <optional>
#include <thread>

#include "util/timer.h"
#include "video/frame_source.h"

namespace anchorloc {

struct ArrivedFrame {
  SourceFrame frame;
  double arrival_s = 0.0;  // since the feed started
};

class LiveFeed {
 public:
  // fps > 0: the k-th frame (from 0) arrives k / fps s after the start, or
  // when read if that is later (a camera at that rate). fps 0: a video frame
  // at its timestamp after the first one's, any other frame when read (a
  // folder watched as it grows).
  LiveFeed(std::unique_ptr<FrameSource> source, double fps);
  ~LiveFeed();  // stops reading and joins the thread
  LiveFeed(const LiveFeed&) = delete;
  LiveFeed& operator=(const LiveFeed&) = delete;

  // The next arrived frame, in source order: waits for one if `wait`, else
  // nullopt if none has arrived yet. nullopt once the source has ended and
  // every frame was taken (Ended() then). Rethrows the source's error, once,
  // in place of the frame that failed; the feed has then ended.
  std::optional<ArrivedFrame> Next(bool wait);
  bool Ended() const;
  // Seconds since the feed started (the clock of arrival_s).
  double Now() const { return clock_.ElapsedSeconds(); }

 private:
  void Read();

  std::unique_ptr<FrameSource> source_;
  const double fps_;
  const Timer clock_;
  mutable std::mutex mutex_;
  std::condition_variable changed_;
  std::deque<ArrivedFrame> arrived_;
  bool source_ended_ = false;
  bool stop_ = false;
  std::exception_ptr error_;
  std::thread reader_;
};

}  // namespace anchorloc
