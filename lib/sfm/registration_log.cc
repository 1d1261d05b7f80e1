#include "sfm/registration_log.h"

#include <fstream>
#include <iomanip>

#include "util/error.h"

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

void WriteRegistrationLog(const std::vector<FrameRecord>& frames,
                          const std::filesystem::path& path) {
  std::ofstream stream(path);
  if (!stream) ThrowError(path.string(), ": cannot open for writing");
  stream << "name,registered,how,spatial_candidates,retrieval_candidates,temporal_candidates,"
            "matches_2d3d,inliers,mean_reproj_error_px,ms,prior_gated,anchor_jump,anchor_jump_deg,"
            "anchor_check\n";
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
    stream << ',' << AnchorCheckName(frame.anchor_check) << '\n';
  }
  stream.close();
  if (!stream) ThrowError(path.string(), ": write failed");
}

}  // namespace anchorloc
