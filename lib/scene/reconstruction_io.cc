#include "scene/reconstruction_io.h"

#include <array>
#include <cmath>
#include <limits>
#include <set>

#include <glog/logging.h>

#include "util/error.h"
#include "util/file.h"

namespace anchorloc {
namespace fs = std::filesystem;
namespace {

constexpr std::array<const char*, 3> kModelStems = {"cameras", "images", "points3D"};

bool HasAllFiles(const fs::path& folder, const std::string& extension) {
  std::error_code ec;
  for (const char* stem : kModelStems) {
    if (!fs::is_regular_file(folder / (std::string(stem) + extension), ec)) return false;
  }
  return true;
}

}  // namespace

std::vector<std::string> UnknownModelFolderFiles(const fs::path& folder,
                                                 const std::string& extension) {
  std::set<std::string> known;
  for (const char* stem : kModelStems) known.insert(std::string(stem) + extension);
  // colmap 3.8's mapper writes its options beside every model it saves; our
  // commands write their logs, lists and trajectory beside theirs (and a
  // checkpoint its state; video_register its frame table and database, and
  // live its latency table and streamed poses).
  for (const char* name : {"project.ini", "anchor_log.csv", "anchors.txt", "registration_log.csv",
                           "trajectory.txt", "matches.txt", "state.txt", "frames.csv",
                           "database.db", "latency.csv", "live_trajectory.txt"}) {
    known.insert(name);
  }
  std::set<std::string> unknown;  // sorted, so the warnings are reproducible
  for (const fs::directory_entry& entry : fs::directory_iterator(folder)) {
    const std::string name = entry.path().filename().string();
    if (known.count(name) == 0) unknown.insert(name);
  }
  return {unknown.begin(), unknown.end()};
}

Reconstruction ReadReconstruction(const fs::path& folder) {
  RequireDirectory(folder, "model folder");
  std::string extension;
  if (HasAllFiles(folder, ".bin")) {
    extension = ".bin";
  } else if (HasAllFiles(folder, ".txt")) {
    extension = ".txt";
  } else {
    // A partial model (a copy that stopped half way): name what is missing.
    for (const char* ext : {".bin", ".txt"}) {
      std::string missing;
      size_t num_missing = 0;
      for (const char* stem : kModelStems) {
        std::error_code ec;
        if (fs::is_regular_file(folder / (std::string(stem) + ext), ec)) continue;
        missing += StrCat(num_missing++ > 0 ? " and " : "", stem, ext);
      }
      if (num_missing < kModelStems.size()) {
        ThrowError("model folder ", folder.string(), ": ", missing,
                   num_missing > 1 ? " are" : " is", " missing");
      }
    }
    ThrowError("model folder ", folder.string(),
               " holds neither cameras.bin, images.bin, points3D.bin nor "
               "cameras.txt, images.txt, points3D.txt");
  }
  for (const std::string& name : UnknownModelFolderFiles(folder, extension)) {
    LOG(WARNING) << folder.string() << ": ignoring " << name << " (not part of a COLMAP 3.8 "
                 << extension << " model)";
  }
  return extension == ".bin" ? ReadReconstructionBinary(folder) : ReadReconstructionText(folder);
}

namespace internal {

std::string CameraProblem(const Camera& camera) {
  const size_t expected = CameraModelNumParams(camera.model_id);
  if (camera.params.size() != expected) {
    return StrCat(CameraModelName(camera.model_id), " takes ", expected, " parameters (",
                  CameraModelParamsInfo(camera.model_id), "), got ", camera.params.size());
  }
  for (size_t i = 0; i < camera.params.size(); ++i) {
    if (!std::isfinite(camera.params[i])) {
      return StrCat("parameter ", i, " is ", camera.params[i]);
    }
  }
  return "";
}

std::string QuaternionProblem(const Eigen::Quaterniond& rotation) {
  const Eigen::Vector4d qvec(rotation.w(), rotation.x(), rotation.y(), rotation.z());
  if (!qvec.allFinite()) {
    return StrCat("quaternion (", qvec.transpose(), ") is not finite");
  }
  const double norm = qvec.norm();
  if (!(std::abs(norm - 1.0) <= kMaxQuaternionNormError)) {
    return StrCat("quaternion (qw qx qy qz) = (", qvec.transpose(),
                  ") is not a unit quaternion: its norm is ", norm, ", off by more than ",
                  kMaxQuaternionNormError);
  }
  return "";
}

Eigen::Vector4d QvecForWriting(const Eigen::Quaterniond& rotation) {
  const Eigen::Vector4d qvec(rotation.w(), rotation.x(), rotation.y(), rotation.z());
  const double norm = qvec.norm();
  if (norm == 0.0) return Eigen::Vector4d(1.0, 0.0, 0.0, 0.0);
  // COLMAP divides by the norm on every write, but dividing a quaternion that
  // is already unit to rounding changes its last bits about a third of the
  // time, so re-writing COLMAP's files would not reproduce them. Such a
  // quaternion (|norm - 1| is at most 1.5 eps after one division) is written
  // as it is; any other is normalized exactly as COLMAP does.
  constexpr double kUnitTolerance = 4 * std::numeric_limits<double>::epsilon();
  if (std::abs(norm - 1.0) <= kUnitTolerance) return qvec;
  return qvec / norm;
}

size_t NumObservationsOfImages(const Reconstruction& reconstruction) {
  size_t num_observations = 0;
  for (const image_t image_id : reconstruction.ImageIds()) {
    num_observations += reconstruction.GetImage(image_id).NumPoints3D();
  }
  return num_observations;
}

}  // namespace internal
}  // namespace anchorloc
