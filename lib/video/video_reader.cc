#include "video/video_reader.h"

#include <cstring>

extern "C" {
#include <libavcodec/avcodec.h>
#include <libavformat/avformat.h>
#include <libavutil/imgutils.h>
#include <libswscale/swscale.h>
}

#include "util/error.h"
#include "util/option_check.h"

namespace anchorloc {

bool VideoReaderOptions::Check() const {
  CHECK_OPTION_GE(frame_step, 1);
  CHECK_OPTION_GE(start_time_s, 0.0);
  return true;
}

namespace {

std::string AvError(int code) {
  char text[AV_ERROR_MAX_STRING_SIZE] = {0};
  av_strerror(code, text, sizeof(text));
  return text;
}

}  // namespace

struct VideoReader::Impl {
  std::string path;
  VideoReaderOptions options;
  AVFormatContext* format = nullptr;
  AVCodecContext* codec = nullptr;
  SwsContext* scaler = nullptr;
  AVPacket* packet = nullptr;
  AVFrame* frame = nullptr;
  int stream_index = -1;
  int64_t num_decoded = 0;
  int64_t first_pts = AV_NOPTS_VALUE;
  bool flushed = false;  // the end of the file was sent to the decoder
  bool done = false;

  ~Impl() {
    sws_freeContext(scaler);
    av_frame_free(&frame);
    av_packet_free(&packet);
    avcodec_free_context(&codec);
    avformat_close_input(&format);
  }

  AVStream* stream() const { return format->streams[stream_index]; }

  // The decoded frame's time (s from the first frame).
  double TimeOf(const AVFrame& decoded) {
    const int64_t pts = decoded.best_effort_timestamp;
    if (pts == AV_NOPTS_VALUE) {
      const double rate = av_q2d(stream()->avg_frame_rate);
      return rate > 0.0 ? static_cast<double>(num_decoded) / rate : 0.0;
    }
    if (first_pts == AV_NOPTS_VALUE) first_pts = pts;
    return static_cast<double>(pts - first_pts) * av_q2d(stream()->time_base);
  }

  Bitmap ToGrey(const AVFrame& decoded) {
    if (decoded.width != codec->width || decoded.height != codec->height) {
      ThrowError(path, ": frame ", num_decoded, " is ", decoded.width, " x ", decoded.height,
                 ", the stream's first ", codec->width, " x ", codec->height,
                 " (a stream changing size is not supported)");
    }
    if (scaler == nullptr) {
      scaler = sws_getContext(
          decoded.width, decoded.height, static_cast<AVPixelFormat>(decoded.format), decoded.width,
          decoded.height, AV_PIX_FMT_GRAY8, SWS_POINT, nullptr, nullptr, nullptr);
      if (scaler == nullptr) {
        ThrowError(path, ": cannot convert pixel format ",
                   av_get_pix_fmt_name(static_cast<AVPixelFormat>(decoded.format)), " to grey");
      }
      // Limited-range luma (16 to 235, most video) is stretched to 0 to 255.
      const int* coefficients = sws_getCoefficients(SWS_CS_DEFAULT);
      sws_setColorspaceDetails(scaler, coefficients, decoded.color_range == AVCOL_RANGE_JPEG,
                               coefficients, 1, 0, 1 << 16, 1 << 16);
    }
    Bitmap grey(decoded.width, decoded.height, 1);
    uint8_t* planes[4] = {grey.data.data(), nullptr, nullptr, nullptr};
    int strides[4] = {grey.width, 0, 0, 0};
    sws_scale(scaler, decoded.data, decoded.linesize, 0, decoded.height, planes, strides);
    return grey;
  }
};

VideoReader::VideoReader(const std::filesystem::path& path, const VideoReaderOptions& options)
    : impl_(std::make_unique<Impl>()) {
  ThrowIfInvalid(options, "VideoReaderOptions");
  av_log_set_level(AV_LOG_FATAL);  // errors are reported by the exceptions below
  Impl& d = *impl_;
  d.path = path.string();
  d.options = options;
  if (!std::filesystem::is_regular_file(path)) ThrowError(d.path, ": no such video file");
  int status = avformat_open_input(&d.format, d.path.c_str(), nullptr, nullptr);
  if (status < 0) ThrowError(d.path, ": cannot open the video: ", AvError(status));
  status = avformat_find_stream_info(d.format, nullptr);
  if (status < 0) ThrowError(d.path, ": cannot read its streams: ", AvError(status));
  const AVCodec* decoder = nullptr;
  d.stream_index = av_find_best_stream(d.format, AVMEDIA_TYPE_VIDEO, -1, -1, &decoder, 0);
  if (d.stream_index == AVERROR_STREAM_NOT_FOUND) ThrowError(d.path, ": no video stream");
  if (d.stream_index < 0 || decoder == nullptr) {
    const AVStream* any = nullptr;
    for (unsigned i = 0; i < d.format->nb_streams; ++i) {
      if (d.format->streams[i]->codecpar->codec_type == AVMEDIA_TYPE_VIDEO)
        any = d.format->streams[i];
    }
    ThrowError(d.path, ": no decoder for its video codec ",
               any != nullptr ? avcodec_get_name(any->codecpar->codec_id) : "(unknown)");
  }
  d.codec = avcodec_alloc_context3(decoder);
  if (d.codec == nullptr) ThrowError(d.path, ": cannot allocate a decoder");
  status = avcodec_parameters_to_context(d.codec, d.stream()->codecpar);
  if (status < 0) ThrowError(d.path, ": bad codec parameters: ", AvError(status));
  d.codec->thread_count = 1;  // the caller's threads extract features
  status = avcodec_open2(d.codec, decoder, nullptr);
  if (status < 0)
    ThrowError(d.path, ": cannot open the ", decoder->name, " decoder: ", AvError(status));
  if (d.codec->width <= 0 || d.codec->height <= 0)
    ThrowError(d.path, ": the video has no frame size");
  d.packet = av_packet_alloc();
  d.frame = av_frame_alloc();
  if (d.packet == nullptr || d.frame == nullptr) ThrowError(d.path, ": out of memory");
}

VideoReader::~VideoReader() = default;

int VideoReader::width() const { return impl_->codec->width; }
int VideoReader::height() const { return impl_->codec->height; }
double VideoReader::frame_rate() const { return av_q2d(impl_->stream()->avg_frame_rate); }
std::string VideoReader::codec_name() const { return impl_->codec->codec->name; }

std::optional<VideoFrame> VideoReader::Next() {
  Impl& d = *impl_;
  while (!d.done) {
    const int received = avcodec_receive_frame(d.codec, d.frame);
    if (received == 0) {
      const int64_t index = d.num_decoded;
      const double time_s = d.TimeOf(*d.frame);
      ++d.num_decoded;
      if (d.options.end_time_s >= 0.0 && time_s > d.options.end_time_s) {
        d.done = true;
        break;
      }
      const bool selected = time_s >= d.options.start_time_s && index % d.options.frame_step == 0;
      if (selected) {
        VideoFrame frame;
        frame.index = index;
        frame.time_s = time_s;
        frame.grey = d.ToGrey(*d.frame);
        av_frame_unref(d.frame);
        return frame;
      }
      av_frame_unref(d.frame);
      continue;
    }
    if (received == AVERROR_EOF) {
      d.done = true;
      // A container that declares more frames than it gave is cut short.
      const int64_t declared = d.stream()->nb_frames;
      if (declared > 0 && d.num_decoded < declared) {
        ThrowError(d.path, ": the video ends after ", d.num_decoded, " of its ", declared,
                   " frames (truncated or corrupt)");
      }
      break;
    }
    if (received != AVERROR(EAGAIN)) {
      ThrowError(d.path, ": decoding failed after frame ", d.num_decoded, ": ", AvError(received));
    }
    // The decoder wants input: the next packet of the stream, or the end.
    if (d.flushed) ThrowError(d.path, ": the decoder stalled after frame ", d.num_decoded);
    const int read = av_read_frame(d.format, d.packet);
    if (read == AVERROR_EOF) {
      avcodec_send_packet(d.codec, nullptr);
      d.flushed = true;
      continue;
    }
    if (read < 0) {
      ThrowError(d.path, ": cannot read the video after frame ", d.num_decoded, ": ",
                 AvError(read));
    }
    if (d.packet->stream_index == d.stream_index) {
      const int sent = avcodec_send_packet(d.codec, d.packet);
      if (sent < 0 && sent != AVERROR(EAGAIN)) {
        av_packet_unref(d.packet);
        ThrowError(d.path, ": corrupt data after frame ", d.num_decoded, ": ", AvError(sent));
      }
    }
    av_packet_unref(d.packet);
  }
  return std::nullopt;
}

}  // namespace anchorloc
