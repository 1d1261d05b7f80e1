// Textures of the combustion-chamber scene (combustor_scene.h): liner metal
// with cooling holes, the dome with its swirlers, the exit vanes, soot, and
// small generic wrappers (products, patches) to compose them.
#pragma once

#include <vector>

#include <Eigen/Core>

#include "synthetic/texture.h"

namespace anchorloc {

// A texture multiplied by a factor texture: albedo = base * factor.
class ProductTexture : public Texture {
 public:
  ProductTexture(TexturePtr base, TexturePtr factor);
  double Albedo(const Eigen::Vector2d& uv_mm) const override;

 private:
  TexturePtr base_;
  TexturePtr factor_;
};

// `patch` inside a disc of `radius_mm` about `center_mm`, `base` outside,
// blended over an anti-aliased rim.
class PatchTexture : public Texture {
 public:
  PatchTexture(TexturePtr base, TexturePtr patch, const Eigen::Vector2d& center_mm,
               double radius_mm, double edge_width_mm = 0.2);
  double Albedo(const Eigen::Vector2d& uv_mm) const override;

 private:
  TexturePtr base_;
  TexturePtr patch_;
  Eigen::Vector2d center_mm_;
  double radius_mm_;
  double edge_width_mm_;
};

// Where the surface coordinates of a soot field come from.
enum class RingCoordinates {
  kCylinder,  // uv = (radius * angle, height), as CylinderSurface
  kPlane,     // uv = plane coordinates centred on the engine axis, as AnnulusSurface
};

// Soot and heat tint: an albedo factor in [1 - strength, 1] that varies
// slowly around the ring (fBm over the ring angle, periodic), plus darker
// streaks downstream of each of `num_swirlers` nozzles, slanted by the swirl.
struct SootOptions {
  double strength = 0.25;                 // largest albedo loss of the slow soot field
  double cell_size_deg = 40.0;            // ring angle of the coarsest soot cell
  double streak_strength = 0.12;          // albedo loss at a streak's centre line
  double streak_width_deg = 3.0;          // Gaussian half-width of a streak (ring angle)
  double streak_slant_deg_per_mm = 0.15;  // streak angle shift per mm below the dome
  int num_swirlers = 20;
  double swirler_angle_deg = 0.0;  // ring angle of the first swirler
  double dome_height_mm = 80.0;    // where the streaks start
  uint64_t seed = 7;
  bool Check() const;
};

class SootTexture : public Texture {
 public:
  // `radius_mm` converts kCylinder's u to an angle; kPlane ignores it.
  SootTexture(const SootOptions& options, RingCoordinates coordinates, double radius_mm,
              double height_mm);
  double Albedo(const Eigen::Vector2d& uv_mm) const override;
  // The factor at a ring angle (rad) and height (mm).
  double Factor(double angle_rad, double height_mm) const;

 private:
  SootOptions options_;
  RingCoordinates coordinates_;
  double radius_mm_;
  double height_mm_;  // kPlane: the plane's height (for the streaks)
  FbmNoiseTexture noise_;
};

// The dome: `num_swirlers` identical swirlers on a circle, each a fuel
// nozzle (a dark orifice in a bright tip: the landmark), slanted vanes, a
// cup and a ring of cooling holes; concentric rows of cooling holes near
// both liners. Drawn over a base (the dome metal) in plane coordinates
// centred on the engine axis.
struct SwirlerDomeOptions {
  int num_swirlers = 20;
  double swirler_circle_radius_mm = 130.0;
  double first_swirler_angle_deg = 0.0;
  double orifice_radius_mm = 3.0;     // dark nozzle orifice
  double tip_radius_mm = 5.5;         // bright nozzle tip around it
  double vane_inner_radius_mm = 6.5;  // vanes between here and the cup
  double cup_radius_mm = 12.0;
  double cup_rim_radius_mm = 14.0;
  int num_vanes = 12;
  double vane_twist_rad_per_mm = 0.12;
  double cooling_ring_radius_mm = 18.5;  // holes around each swirler
  int num_cooling_ring_holes = 16;
  double hole_radius_mm = 0.6;
  // Rows of dome cooling holes (radius from the axis, mm) and their pitch.
  std::vector<double> hole_row_radii_mm = {104.0, 108.0, 152.0, 156.0};
  double hole_row_pitch_mm = 4.0;
  bool Check() const;
};

class SwirlerDomeTexture : public Texture {
 public:
  SwirlerDomeTexture(TexturePtr base, const SwirlerDomeOptions& options);
  double Albedo(const Eigen::Vector2d& uv_mm) const override;
  // Plane coordinates of swirler k's nozzle centre.
  Eigen::Vector2d SwirlerCenter(int k) const;

 private:
  TexturePtr base_;
  SwirlerDomeOptions options_;
};

// The combustor exit: dark, with `num_vanes` bright slanted leading edges
// of the turbine nozzle vanes seen through it (plane coordinates on the axis).
class ExitVanesTexture : public Texture {
 public:
  ExitVanesTexture(TexturePtr base, int num_vanes, double vane_width_mm, double slant_rad_per_mm,
                   double vane_albedo);
  double Albedo(const Eigen::Vector2d& uv_mm) const override;

 private:
  TexturePtr base_;
  int num_vanes_;
  double vane_width_mm_;
  double slant_rad_per_mm_;
  double vane_albedo_;
};

}  // namespace anchorloc
