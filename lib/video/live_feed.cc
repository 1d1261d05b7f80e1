#include "video/live_feed.h"

#include <chrono>

#include "util/error.h"

namespace anchorloc {

LiveFeed::LiveFeed(std::unique_ptr<FrameSource> source, double fps)
    : source_(std::move(source)), fps_(fps) {
  if (source_ == nullptr) ThrowError("LiveFeed: no frame source");
  if (!(fps >= 0.0)) ThrowError("LiveFeed: the frame rate must be >= 0, got ", fps);
  reader_ = std::thread([this] { Read(); });
}

LiveFeed::~LiveFeed() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stop_ = true;
  }
  changed_.notify_all();
  reader_.join();
}

void LiveFeed::Read() {
  std::optional<double> first_time_s;
  for (int64_t k = 0;; ++k) {
    std::optional<SourceFrame> frame;
    try {
      frame = source_->Next();
    } catch (...) {
      std::lock_guard<std::mutex> lock(mutex_);
      error_ = std::current_exception();
      source_ended_ = true;
      changed_.notify_all();
      return;
    }
    if (!frame) break;
    std::optional<double> due_s;
    if (fps_ > 0.0) {
      due_s = static_cast<double>(k) / fps_;
    } else if (frame->time_s >= 0.0) {
      if (!first_time_s) first_time_s = frame->time_s;
      due_s = frame->time_s - *first_time_s;
    }
    std::unique_lock<std::mutex> lock(mutex_);
    if (due_s) {
      // Sleeps until due; a stop wakes it.
      const auto due = std::chrono::steady_clock::now() +
                       std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                           std::chrono::duration<double>(*due_s - Now()));
      changed_.wait_until(lock, due, [this] { return stop_; });
    }
    if (stop_) return;
    arrived_.push_back({std::move(*frame), Now()});
    changed_.notify_all();
  }
  std::lock_guard<std::mutex> lock(mutex_);
  source_ended_ = true;
  changed_.notify_all();
}

std::optional<ArrivedFrame> LiveFeed::Next(bool wait) {
  std::unique_lock<std::mutex> lock(mutex_);
  if (wait) changed_.wait(lock, [this] { return !arrived_.empty() || source_ended_; });
  if (arrived_.empty()) {
    if (source_ended_ && error_) {
      std::exception_ptr error = error_;
      error_ = nullptr;
      std::rethrow_exception(error);
    }
    return std::nullopt;
  }
  ArrivedFrame frame = std::move(arrived_.front());
  arrived_.pop_front();
  return frame;
}

bool LiveFeed::Ended() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return source_ended_ && arrived_.empty() && error_ == nullptr;
}

}  // namespace anchorloc
