#include "synthetic/synthetic_scene.h"

#include "util/error.h"

namespace anchorloc {

int SyntheticScene::AddSurface(std::shared_ptr<const Surface> surface) {
  if (!surface) ThrowError("SyntheticScene: null surface");
  bounds_.push_back(surface->Bounds());
  surfaces_.push_back(std::move(surface));
  return static_cast<int>(surfaces_.size()) - 1;
}

std::optional<SurfaceHit> SyntheticScene::Intersect(const Ray& ray, double t_min,
                                                    double t_max) const {
  int nearest = -1;
  for (size_t index = 0; index < surfaces_.size(); ++index) {
    if (!bounds_[index].MayHit(ray, t_min, t_max)) continue;
    // Shrinking t_max to the nearest hit so far prunes farther surfaces.
    double t = 0.0;
    if (!surfaces_[index]->IntersectDistance(ray, t_min, t_max, &t)) continue;
    t_max = t;
    nearest = static_cast<int>(index);
  }
  if (nearest < 0) return std::nullopt;
  SurfaceHit hit = surfaces_[nearest]->HitAt(ray, t_max);
  hit.surface_index = nearest;
  return hit;
}

const Surface& SyntheticScene::GetSurface(int index) const {
  if (index < 0 || static_cast<size_t>(index) >= surfaces_.size()) {
    ThrowError("SyntheticScene: no surface with index ", index);
  }
  return *surfaces_[index];
}

}  // namespace anchorloc
