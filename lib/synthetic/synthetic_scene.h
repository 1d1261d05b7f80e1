// A set of textured surfaces that rays are cast against.
#pragma once

#include <memory>
#include <optional>
#include <vector>

#include "synthetic/surface.h"

namespace anchorloc {

// The world (mm) as a list of surfaces; the nearest hit along a ray wins.
// Each surface's bounding sphere is tested first, so small parts (a probe
// tube, a boss) cost little for the rays that miss them.
class SyntheticScene {
 public:
  // Adds a surface; returns its index (SurfaceHit::surface_index).
  int AddSurface(std::shared_ptr<const Surface> surface);

  // Nearest hit over all surfaces with t in (t_min, t_max), or nullopt.
  std::optional<SurfaceHit> Intersect(const Ray& ray, double t_min = 1e-9,
                                      double t_max = 1e12) const;

  size_t NumSurfaces() const { return surfaces_.size(); }
  const Surface& GetSurface(int index) const;

 private:
  std::vector<std::shared_ptr<const Surface>> surfaces_;
  std::vector<BoundingSphere> bounds_;  // surfaces_[i]->Bounds()
};

}  // namespace anchorloc
