#include "synthetic/synthetic_scene.h"

#include "util/error.h"

namespace anchorloc {

int SyntheticScene::AddSurface(std::shared_ptr<const Surface> surface) {
  if (!surface) ThrowError("SyntheticScene: null surface");
  surfaces_.push_back(std::move(surface));
  return static_cast<int>(surfaces_.size()) - 1;
}

std::optional<SurfaceHit> SyntheticScene::Intersect(const Ray& ray, double t_min,
                                                    double t_max) const {
  std::optional<SurfaceHit> nearest;
  for (size_t index = 0; index < surfaces_.size(); ++index) {
    // Shrinking t_max to the nearest hit so far prunes farther surfaces.
    std::optional<SurfaceHit> hit = surfaces_[index]->Intersect(ray, t_min, t_max);
    if (!hit) continue;
    t_max = hit->t;
    hit->surface_index = static_cast<int>(index);
    nearest = hit;
  }
  return nearest;
}

const Surface& SyntheticScene::GetSurface(int index) const {
  if (index < 0 || static_cast<size_t>(index) >= surfaces_.size()) {
    ThrowError("SyntheticScene: no surface with index ", index);
  }
  return *surfaces_[index];
}

}  // namespace anchorloc
