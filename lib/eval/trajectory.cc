#include "eval/trajectory.h"

#include "scene/reconstruction.h"
#include "util/error.h"

namespace anchorloc {

void Trajectory::Add(const std::string& name, const Rigid3d& cam_from_world,
                     const std::string& source) {
  if (name.empty()) ThrowError(source, ": frame with an empty name");
  if (!poses_.emplace(name, cam_from_world).second) {
    ThrowError(source, ": frame name '", name, "' appears twice");
  }
  names_.push_back(name);
}

const Rigid3d* Trajectory::Find(const std::string& name) const {
  const auto it = poses_.find(name);
  return it == poses_.end() ? nullptr : &it->second;
}

std::string BaseName(const std::string& name) {
  const size_t slash = name.find_last_of('/');
  return slash == std::string::npos ? name : name.substr(slash + 1);
}

Trajectory WithBaseNames(const Trajectory& trajectory, const std::string& source) {
  Trajectory renamed;
  std::unordered_map<std::string, std::string> full_names;
  for (const std::string& name : trajectory.Names()) {
    const std::string base = BaseName(name);
    const auto [it, inserted] = full_names.emplace(base, name);
    if (!inserted) {
      ThrowError(source, ": frames '", it->second, "' and '", name, "' share the base name '", base,
                 "'; match by full names");
    }
    renamed.Add(base, *trajectory.Find(name), source);
  }
  return renamed;
}

Trajectory TrajectoryFromReconstruction(const Reconstruction& reconstruction,
                                        const std::string& source) {
  Trajectory trajectory;
  for (const image_t image_id : reconstruction.ImageIds()) {
    const Image& image = reconstruction.GetImage(image_id);
    trajectory.Add(image.name, image.cam_from_world, StrCat(source, ": image ", image_id));
  }
  return trajectory;
}

}  // namespace anchorloc
