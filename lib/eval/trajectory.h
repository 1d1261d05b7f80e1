// A camera trajectory: cam_from_world poses keyed by image name, in the order
// they were read. Evaluation pairs frames by name, never by image id.
#pragma once

#include <string>
#include <unordered_map>
#include <vector>

#include "geometry/rigid3.h"

namespace anchorloc {

class Reconstruction;

// Named camera poses; names are unique and keep their insertion order.
class Trajectory {
 public:
  // Adds a frame; throws anchorloc::Error (prefixed with `source`) if the
  // name is empty or already present.
  void Add(const std::string& name, const Rigid3d& cam_from_world,
           const std::string& source = "trajectory");

  // The pose of the named frame, or nullptr if the trajectory lacks it.
  const Rigid3d* Find(const std::string& name) const;
  bool Contains(const std::string& name) const { return Find(name) != nullptr; }

  // Frame names in insertion order.
  const std::vector<std::string>& Names() const { return names_; }
  size_t Size() const { return names_.size(); }
  bool Empty() const { return names_.empty(); }

 private:
  std::vector<std::string> names_;
  std::unordered_map<std::string, Rigid3d> poses_;
};

// The image name without its folders ("db1/000017.png" -> "000017.png").
std::string BaseName(const std::string& name);

// The trajectory with every frame renamed to its BaseName, in the same order;
// throws anchorloc::Error (naming `source` and both frames) if two frames
// share a base name.
Trajectory WithBaseNames(const Trajectory& trajectory, const std::string& source = "trajectory");

// The registered images of a model as a trajectory, in the model's image
// order; throws if two images share a name.
Trajectory TrajectoryFromReconstruction(const Reconstruction& reconstruction,
                                        const std::string& source = "model");

}  // namespace anchorloc
