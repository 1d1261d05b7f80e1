// Procedural textures: albedo in [0, 1] as a pure function of a surface's 2D
// coordinates in millimetres, so a surface point looks the same from every
// view (what SIFT matching and exact ground truth need).
#pragma once

#include <memory>
#include <vector>

#include <Eigen/Core>

namespace anchorloc {

// Albedo of a surface as a function of surface coordinates (u, v) in mm.
class Texture {
 public:
  virtual ~Texture() = default;
  // Albedo in [0, 1] at surface coordinates uv (mm).
  virtual double Albedo(const Eigen::Vector2d& uv_mm) const = 0;
};

using TexturePtr = std::shared_ptr<const Texture>;

// The same albedo everywhere.
class ConstantTexture : public Texture {
 public:
  explicit ConstantTexture(double albedo) : albedo_(albedo) {}
  double Albedo(const Eigen::Vector2d& uv_mm) const override;

 private:
  double albedo_;
};

// Fractal (fBm) value noise: sum of octaves of smoothly interpolated random
// lattice values (Perlin, "An image synthesizer", SIGGRAPH 1985).
struct FbmNoiseOptions {
  // Lattice spacing of the coarsest octave (mm).
  double cell_size_mm = 10.0;
  // Number of octaves; each halves the cell size.
  int num_octaves = 4;
  // Amplitude ratio between successive octaves.
  double gain = 0.5;
  // Albedo = mean + contrast * noise, noise roughly in [-1, 1], clamped to [0, 1].
  double mean = 0.5;
  double contrast = 0.4;
  // If > 0, the noise repeats in u with this period (mm), e.g. the
  // circumference of a cylinder, so the seam is invisible. The coarsest cell
  // is shrunk to divide the period evenly.
  double u_period_mm = 0.0;
  uint64_t seed = 1;
  bool Check() const;
};

class FbmNoiseTexture : public Texture {
 public:
  explicit FbmNoiseTexture(const FbmNoiseOptions& options);
  double Albedo(const Eigen::Vector2d& uv_mm) const override;
  // The raw noise in about [-1, 1] (before mean/contrast/clamping).
  double Noise(const Eigen::Vector2d& uv_mm) const;

 private:
  FbmNoiseOptions options_;
  double cell_size_mm_;       // after fitting to u_period_mm
  int64_t period_cells_ = 0;  // cells per u period of the coarsest octave; 0 = none
  double normalization_;
};

// Random discs scattered on a jittered grid over a base texture, each with
// its own radius and albedo (blob-like features for SIFT).
struct RandomSpotsOptions {
  double cell_size_mm = 8.0;  // one candidate spot per cell
  double probability = 0.6;   // chance that a cell holds a spot
  double min_radius_mm = 0.8;
  double max_radius_mm = 2.5;  // must not exceed cell_size_mm
  double min_albedo = 0.0;
  double max_albedo = 1.0;
  double edge_width_mm = 0.2;  // width of the anti-aliased rim
  double u_period_mm = 0.0;    // as FbmNoiseOptions::u_period_mm
  uint64_t seed = 2;
  bool Check() const;
};

class RandomSpotsTexture : public Texture {
 public:
  RandomSpotsTexture(TexturePtr base, const RandomSpotsOptions& options);
  double Albedo(const Eigen::Vector2d& uv_mm) const override;

 private:
  TexturePtr base_;
  RandomSpotsOptions options_;
  double cell_size_mm_;
  int64_t period_cells_ = 0;
  double reach_squared_ = 0.0;  // (largest radius + rim)^2: farther spots cannot cover
};

// Parallel stripes over a base texture.
struct StripesOptions {
  double period_mm = 10.0;
  double duty = 0.5;       // fraction of a period covered by a stripe
  double angle_rad = 0.0;  // stripe normal direction, from the u axis
  double albedo = 0.1;     // stripe albedo
  double opacity = 1.0;    // 0 = invisible, 1 = opaque
  double edge_width_mm = 0.2;
  bool Check() const;
};

class StripesTexture : public Texture {
 public:
  StripesTexture(TexturePtr base, const StripesOptions& options);
  double Albedo(const Eigen::Vector2d& uv_mm) const override;

 private:
  TexturePtr base_;
  StripesOptions options_;
};

// Rows of identical round holes (e.g. cooling holes) over a base texture:
// hole centres at origin + (i * pitch_u + row_offset, j * pitch_v), with
// every odd row shifted by stagger * pitch_u.
struct HoleGridOptions {
  Eigen::Vector2d origin_mm = Eigen::Vector2d::Zero();
  double pitch_u_mm = 10.0;
  double pitch_v_mm = 10.0;
  double stagger = 0.5;
  int first_row = 0;  // rows first_row .. last_row (inclusive) exist
  int last_row = 0;
  double radius_mm = 1.5;
  double albedo = 0.03;       // inside the hole
  double rim_width_mm = 0.0;  // a ring around each hole; 0 = none
  double rim_albedo = 0.8;
  double edge_width_mm = 0.15;
  double u_period_mm = 0.0;  // if > 0, pitch_u is fitted to divide it
  bool Check() const;
};

class HoleGridTexture : public Texture {
 public:
  HoleGridTexture(TexturePtr base, const HoleGridOptions& options);
  double Albedo(const Eigen::Vector2d& uv_mm) const override;

 private:
  TexturePtr base_;
  HoleGridOptions options_;
  double pitch_u_mm_;
};

// One disc decal (a marker, a port ring) at a known place.
struct DiscDecal {
  Eigen::Vector2d center_mm = Eigen::Vector2d::Zero();
  double radius_mm = 1.0;
  double albedo = 0.0;
};

// Disc decals painted over a base texture in list order (later ones on top),
// e.g. concentric rings for a distinctive port.
class DiscDecalTexture : public Texture {
 public:
  DiscDecalTexture(TexturePtr base, std::vector<DiscDecal> decals, double edge_width_mm = 0.1);
  double Albedo(const Eigen::Vector2d& uv_mm) const override;
  const std::vector<DiscDecal>& decals() const { return decals_; }

 private:
  TexturePtr base_;
  std::vector<DiscDecal> decals_;
  double edge_width_mm_;
};

// Repeats the wedge [-pi/n, pi/n) of a planar texture n times around the
// origin (e.g. 20 identical swirlers on a dome): the albedo at polar angle
// phi is the inner texture's at phi folded into that wedge.
class RotationalRepeatTexture : public Texture {
 public:
  RotationalRepeatTexture(TexturePtr inner, int num_copies);
  double Albedo(const Eigen::Vector2d& uv_mm) const override;

 private:
  TexturePtr inner_;
  int num_copies_;
};

// Coverage in [0, 1] of a shape whose signed distance (mm, negative inside)
// is given, with an anti-aliased rim of the given width.
double EdgeCoverage(double signed_distance_mm, double edge_width_mm);

}  // namespace anchorloc
