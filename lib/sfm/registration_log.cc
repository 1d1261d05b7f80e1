#include "sfm/registration_log.h"

#include <cstdlib>
#include <fstream>
#include <iomanip>
#include <map>
#include <optional>

#include "util/error.h"
#include "util/string.h"

namespace anchorloc {

const char* RegistrationMethodName(RegistrationMethod method) {
  switch (method) {
    case RegistrationMethod::kNone: return "none";
    case RegistrationMethod::kAnchor: return "anchor";
    case RegistrationMethod::kForward: return "forward";
    case RegistrationMethod::kBackward: return "backward";
    case RegistrationMethod::kRetry: return "retry";
    case RegistrationMethod::kRelocalized: return "relocalised";
    case RegistrationMethod::kSingleImage: return "single_image";
    case RegistrationMethod::kBridged: return "bridged";
  }
  return "unknown";
}

const char* AnchorCheckName(AnchorCheck check) {
  switch (check) {
    case AnchorCheck::kNotChecked: return "";
    case AnchorCheck::kNoTrackedPose: return "no_tracked_pose";
    case AnchorCheck::kAgreed: return "agreed";
    case AnchorCheck::kKept: return "kept";
    case AnchorCheck::kYielded: return "yielded";
    case AnchorCheck::kDropped: return "dropped";
  }
  return "unknown";
}

const char* TrackConfidenceName(TrackConfidence confidence) {
  switch (confidence) {
    case TrackConfidence::kNone: return "";
    case TrackConfidence::kTrusted: return "trusted";
    case TrackConfidence::kUnconfirmed: return "unconfirmed";
  }
  return "unknown";
}

const char* PlaceStateName(PlaceState state) {
  switch (state) {
    case PlaceState::kNone: return "";
    case PlaceState::kAnchor: return "anchor";
    case PlaceState::kTracked: return "tracked";
    case PlaceState::kRetried: return "retried";
    case PlaceState::kRelocalized: return "relocalised";
    case PlaceState::kUncertain: return "uncertain";
    case PlaceState::kBridged: return "bridged";
  }
  return "unknown";
}

void WriteRegistrationLog(const std::vector<FrameRecord>& frames,
                          const std::filesystem::path& path) {
  std::ofstream stream(path);
  if (!stream) ThrowError(path.string(), ": cannot open for writing");
  stream << "name,registered,how,spatial_candidates,retrieval_candidates,temporal_candidates,"
            "matches_2d3d,inliers,mean_reproj_error_px,ms,prior_gated,anchor_jump,anchor_jump_deg,"
            "anchor_check,track,state,confidence,rival_ratio,alt_tx,alt_ty,alt_tz\n";
  stream << std::setprecision(6);
  for (const FrameRecord& frame : frames) {
    stream << frame.name << ',' << (frame.registered ? 1 : 0) << ','
           << RegistrationMethodName(frame.method) << ',' << frame.num_spatial << ','
           << frame.num_retrieval << ',' << frame.num_temporal << ',' << frame.num_correspondences
           << ',' << frame.num_inliers << ',' << frame.mean_reproj_error_px << ',' << frame.time_ms
           << ',' << (frame.prior_gated ? 1 : 0) << ',';
    if (frame.anchor_jump) stream << *frame.anchor_jump;
    stream << ',';
    if (frame.anchor_jump_deg) stream << *frame.anchor_jump_deg;
    stream << ',' << AnchorCheckName(frame.anchor_check) << ','
           << TrackConfidenceName(frame.confidence) << ',' << PlaceStateName(frame.state) << ','
           << frame.place_confidence << ',';
    if (frame.rival_ratio) stream << *frame.rival_ratio;
    for (int k = 0; k < 3; ++k) {
      stream << ',';
      if (frame.alternative_center) stream << (*frame.alternative_center)[k];
    }
    stream << '\n';
  }
  stream.close();
  if (!stream) ThrowError(path.string(), ": write failed");
}

namespace {

// The value of an enum (0 to `last`) whose name is `text`.
template <typename Enum>
std::optional<Enum> EnumFromName(const std::string& text, Enum last, const char* (*name)(Enum)) {
  for (int k = 0; k <= static_cast<int>(last); ++k) {
    if (text == name(static_cast<Enum>(k))) return static_cast<Enum>(k);
  }
  return std::nullopt;
}

}  // namespace

std::vector<FrameRecord> ReadRegistrationLog(const std::filesystem::path& path) {
  std::ifstream stream(path);
  if (!stream) ThrowError(path.string(), ": cannot open the registration log");
  std::string text;
  if (!std::getline(stream, text)) ThrowError(path.string(), ": empty, expected a header line");
  std::map<std::string, size_t> columns;
  const std::vector<std::string> header = StringSplit(text, ",");
  for (size_t k = 0; k < header.size(); ++k) columns[StringTrim(header[k])] = k;
  for (const char* required : {"name", "registered", "how"}) {
    if (columns.count(required) == 0) {
      ThrowError(path.string(), ":1: no '", required, "' column in the header");
    }
  }
  std::vector<FrameRecord> frames;
  for (size_t line = 2; std::getline(stream, text); ++line) {
    if (StringTrim(text).empty()) continue;
    const std::vector<std::string> fields = StringSplit(text, ",");
    if (fields.size() < header.size()) {
      ThrowError(path.string(), ":", line, ": ", fields.size(), " fields, the header has ",
                 header.size());
    }
    const auto field = [&](const char* name) -> const std::string* {
      const auto it = columns.find(name);
      return it == columns.end() ? nullptr : &fields[it->second];
    };
    const auto number = [&](const char* name, double* value) {
      const std::string* text_value = field(name);
      if (text_value == nullptr || text_value->empty()) return;
      char* end = nullptr;
      *value = std::strtod(text_value->c_str(), &end);
      if (*end != '\0') {
        ThrowError(path.string(), ":", line, ": ", name, " is not a number: '", *text_value, "'");
      }
    };
    const auto count = [&](const char* name, size_t* value) {
      double number_value = 0.0;
      number(name, &number_value);
      if (number_value < 0.0) ThrowError(path.string(), ":", line, ": ", name, " is negative");
      *value = static_cast<size_t>(number_value);
    };
    FrameRecord frame;
    frame.name = *field("name");
    double registered = 0.0;
    number("registered", &registered);
    frame.registered = registered != 0.0;
    const std::optional<RegistrationMethod> method =
        EnumFromName(*field("how"), RegistrationMethod::kBridged, &RegistrationMethodName);
    if (!method) ThrowError(path.string(), ":", line, ": unknown method '", *field("how"), "'");
    frame.method = *method;
    count("spatial_candidates", &frame.num_spatial);
    count("retrieval_candidates", &frame.num_retrieval);
    count("temporal_candidates", &frame.num_temporal);
    count("matches_2d3d", &frame.num_correspondences);
    count("inliers", &frame.num_inliers);
    number("mean_reproj_error_px", &frame.mean_reproj_error_px);
    number("ms", &frame.time_ms);
    double prior_gated = 0.0;
    number("prior_gated", &prior_gated);
    frame.prior_gated = prior_gated != 0.0;
    for (const auto& [name, jump] : {std::pair{"anchor_jump", &frame.anchor_jump},
                                     std::pair{"anchor_jump_deg", &frame.anchor_jump_deg}}) {
      const std::string* value = field(name);
      if (value == nullptr || value->empty()) continue;
      double number_value = 0.0;
      number(name, &number_value);
      *jump = number_value;
    }
    if (const std::string* check = field("anchor_check"); check != nullptr) {
      const std::optional<AnchorCheck> value =
          EnumFromName(*check, AnchorCheck::kDropped, &AnchorCheckName);
      if (!value) ThrowError(path.string(), ":", line, ": unknown anchor check '", *check, "'");
      frame.anchor_check = *value;
    }
    if (const std::string* track = field("track"); track != nullptr) {
      const std::optional<TrackConfidence> value =
          EnumFromName(*track, TrackConfidence::kUnconfirmed, &TrackConfidenceName);
      if (!value) ThrowError(path.string(), ":", line, ": unknown track '", *track, "'");
      frame.confidence = *value;
    }
    if (const std::string* state = field("state"); state != nullptr) {
      const std::optional<PlaceState> value =
          EnumFromName(*state, PlaceState::kBridged, &PlaceStateName);
      if (!value) ThrowError(path.string(), ":", line, ": unknown state '", *state, "'");
      frame.state = *value;
    }
    number("confidence", &frame.place_confidence);
    if (const std::string* ratio = field("rival_ratio"); ratio != nullptr && !ratio->empty()) {
      double value = 0.0;
      number("rival_ratio", &value);
      frame.rival_ratio = value;
    }
    if (const std::string* x = field("alt_tx"); x != nullptr && !x->empty()) {
      Eigen::Vector3d center;
      number("alt_tx", &center.x());
      number("alt_ty", &center.y());
      number("alt_tz", &center.z());
      frame.alternative_center = center;
    }
    frames.push_back(std::move(frame));
  }
  return frames;
}

}  // namespace anchorloc
