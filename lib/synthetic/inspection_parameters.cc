#include "synthetic/inspection_parameters.h"

#include <cstdio>
#include <sstream>

#include "util/error.h"
#include "util/file.h"
#include "util/string.h"

namespace anchorloc {
namespace {

void AddPass(const std::string& section, InspectionPassOptions* pass,
             std::vector<InspectionParameter>* parameters) {
  auto add = [&](const std::string& field, auto* value, const std::string& help) {
    parameters->push_back({section + "." + field, value, help});
  };
  add("num_frames", &pass->num_frames, "frames in the pass");
  add("frame_rate_hz", &pass->frame_rate_hz, "frames per second (Hz)");
  add("start_angle_deg", &pass->start_angle_deg,
      "ring angle of the first frame (deg; port at Combustor.port_angle_deg)");
  add("sweep_deg", &pass->sweep_deg, "ring angle travelled (deg; sign = direction)");
  add("out_and_back", &pass->out_and_back, "1: out by sweep_deg and back to the start");
  add("radius_mm", &pass->radius_mm, "mean camera distance from the engine axis (mm)");
  add("height_mm", &pass->height_mm, "mean camera height above the exit plane (mm)");
  add("radius_wobble_mm", &pass->radius_wobble_mm, "slow radial drift amplitude (mm)");
  add("height_wobble_mm", &pass->height_wobble_mm, "slow height drift amplitude (mm)");
  add("wobble_cycles", &pass->wobble_cycles, "slow drift cycles over the pass");
  add("yaw_deg", &pass->yaw_deg,
      "view direction from the direction of travel towards the outer liner (deg)");
  add("pitch_deg", &pass->pitch_deg, "view direction towards the dome (deg)");
  add("yaw_wobble_deg", &pass->yaw_wobble_deg, "slow yaw look-around amplitude (deg)");
  add("pitch_wobble_deg", &pass->pitch_wobble_deg, "slow pitch look-around amplitude (deg)");
  add("roll_wobble_deg", &pass->roll_wobble_deg, "slow roll amplitude (deg)");
  add("initial_yaw_offset_deg", &pass->initial_yaw_offset_deg,
      "yaw offset at the first frame (deg), fading out");
  add("initial_turn_s", &pass->initial_turn_s, "time over which the initial yaw offset fades (s)");
  add("port_pitch_offset_deg", &pass->port_pitch_offset_deg,
      "pitch offset at the first and last frame (deg), fading over initial_turn_s");
  add("speed_variation", &pass->speed_variation, "relative speed variation, in [0, 1)");
  add("num_pauses", &pass->num_pauses, "stops during which the probe only looks around");
  add("pause_duration_s", &pass->pause_duration_s, "length of each stop (s)");
  add("pause_look_deg", &pass->pause_look_deg, "yaw turn during each stop (deg)");
  add("pause_pitch_deg", &pass->pause_pitch_deg, "pitch change during each stop (deg)");
  add("jitter_mm", &pass->jitter_mm, "hand jitter amplitude (mm)");
  add("jitter_deg", &pass->jitter_deg, "hand jitter amplitude (deg)");
  add("jitter_hz", &pass->jitter_hz, "hand jitter frequency (Hz)");
  add("exposure_s", &pass->exposure_s, "shutter time (s), for motion blur");
  add("exposure_samples", &pass->exposure_samples,
      "poses sampled over the shutter time (1 = sharp)");
  add("wall_margin_mm", &pass->wall_margin_mm,
      "least camera distance to walls and the probe tube (mm)");
  add("dash_start_s", &pass->dash_start_s,
      "start of a fast, blurred stretch (s from the first frame)");
  add("dash_duration_s", &pass->dash_duration_s, "length of that stretch (s; 0 = none)");
  add("dash_speed_factor", &pass->dash_speed_factor, "speed in it over the speed outside (>= 1)");
  add("dash_exposure_s", &pass->dash_exposure_s, "shutter time of its frames (s)");
  add("dash_exposure_samples", &pass->dash_exposure_samples,
      "poses sampled over that shutter time (1 = sharp)");
}

std::string FormatValue(const std::variant<int*, double*, uint64_t*>& value) {
  if (const auto* i = std::get_if<int*>(&value)) return std::to_string(**i);
  if (const auto* u = std::get_if<uint64_t*>(&value)) return std::to_string(**u);
  char text[64];
  std::snprintf(text, sizeof(text), "%.17g", *std::get<double*>(value));
  return text;
}

// Parses `text` into the bound field; false if it is not a whole number of the type.
bool ParseValue(const std::string& text, const std::variant<int*, double*, uint64_t*>& value) {
  try {
    size_t consumed = 0;
    if (const auto* i = std::get_if<int*>(&value)) {
      const int parsed = std::stoi(text, &consumed);
      if (consumed != text.size()) return false;
      **i = parsed;
    } else if (const auto* u = std::get_if<uint64_t*>(&value)) {
      if (!text.empty() && text[0] == '-') return false;
      const unsigned long long parsed = std::stoull(text, &consumed);
      if (consumed != text.size()) return false;
      **u = parsed;
    } else {
      const double parsed = std::stod(text, &consumed);
      if (consumed != text.size()) return false;
      *std::get<double*>(value) = parsed;
    }
  } catch (const std::exception&) {
    return false;
  }
  return true;
}

}  // namespace

std::vector<InspectionParameter> InspectionParameters(InspectionDatasetOptions* options) {
  std::vector<InspectionParameter> parameters;
  auto add = [&](const std::string& name, auto* value, const std::string& help) {
    parameters.push_back({name, value, help});
  };
  add("seed", &options->seed, "seeds the scene, the passes and the sensor noise");
  add("Camera.width", &options->width, "image width (px)");
  add("Camera.height", &options->height, "image height (px)");
  add("Camera.focal_length_ratio", &options->focal_length_ratio,
      "focal length / width (0.5: 90 deg)");
  add("Camera.radial_distortion", &options->radial_distortion, "SIMPLE_RADIAL k (< 0: barrel)");
  add("Camera.anchor_max_distance_mm", &options->anchor_max_distance_mm,
      "a frame sees the insert point only within this distance (mm)");
  RenderOptions& render = options->render;
  add("Render.supersampling", &render.supersampling, "rays per pixel side");
  add("Render.light_power", &render.light_power, "light irradiance at the reference distance");
  add("Render.light_reference_distance_mm", &render.light_reference_distance_mm,
      "distance of unit irradiance (mm); falls off as 1/d^2");
  add("Render.ambient", &render.ambient, "irradiance everywhere");
  add("Render.vignetting", &render.vignetting, "lens vignetting strength, in [0, 1]");
  add("Render.gamma", &render.gamma, "output encoding gamma");
  add("Render.noise_stddev", &render.noise_stddev, "sensor noise (grey levels)");
  CombustorOptions& c = options->combustor;
  add("Combustor.inner_radius_mm", &c.inner_radius_mm, "inner liner radius (mm)");
  add("Combustor.outer_radius_mm", &c.outer_radius_mm, "outer liner radius (mm)");
  add("Combustor.height_mm", &c.height_mm, "exit plane to dome (mm)");
  add("Combustor.num_swirlers", &c.num_swirlers,
      "identical swirlers on the dome (repetition count)");
  add("Combustor.cooling_hole_pitch_mm", &c.cooling_hole_pitch_mm,
      "effusion hole pitch along a row (mm)");
  add("Combustor.cooling_hole_radius_mm", &c.cooling_hole_radius_mm, "effusion hole radius (mm)");
  add("Combustor.dilution_hole_radius_mm", &c.dilution_hole_radius_mm, "dilution hole radius (mm)");
  add("Combustor.dilution_hole_height_mm", &c.dilution_hole_height_mm,
      "dilution hole row height (mm)");
  add("Combustor.metal_albedo", &c.metal_albedo, "mean metal albedo, in [0, 1]");
  add("Combustor.texture_contrast", &c.texture_contrast, "fine metal noise amplitude (albedo)");
  add("Combustor.texture_cell_mm", &c.texture_cell_mm,
      "coarsest cell of the fine metal noise (mm)");
  add("Combustor.deposit_density_per_cm2", &c.deposit_density_per_cm2,
      "small deposits and pits per cm^2 of wall (0: none; at most 6.25)");
  add("Combustor.deposit_contrast", &c.deposit_contrast, "deposit albedo range about the metal's");
  add("Combustor.soot_strength", &c.soot_strength, "largest albedo loss of the soot field");
  add("Combustor.streak_strength", &c.streak_strength, "albedo loss of the hot streaks");
  add("Combustor.port_angle_deg", &c.port_angle_deg, "ring angle of the insert point (deg)");
  add("Combustor.port_height_mm", &c.port_height_mm, "height of the insert point (mm)");
  add("Combustor.probe_length_mm", &c.probe_length_mm, "guide tube length into the annulus (mm)");
  add("Combustor.probe_radius_mm", &c.probe_radius_mm, "guide tube radius (mm)");
  add("Combustor.texel_mm", &c.texel_mm, "baked texture resolution (mm)");
  AddPass("Db1", &options->db1, &parameters);
  AddPass("Db2", &options->db2, &parameters);
  AddPass("Query", &options->query, &parameters);
  return parameters;
}

std::string FormatSceneFile(const InspectionDatasetOptions& options, const std::string& preset) {
  InspectionDatasetOptions copy = options;
  std::ostringstream text;
  text << "# synthesize_inspection scene: every parameter of this run.\n"
       << "# Repeat it with: synthesize_inspection --scene_path scene.txt --output_path OUT\n"
       << "preset = " << preset << "\n";
  for (const InspectionParameter& parameter : InspectionParameters(&copy)) {
    text << parameter.name << " = " << FormatValue(parameter.value) << "\n";
  }
  return text.str();
}

InspectionDatasetOptions ReadSceneFile(const std::filesystem::path& path, std::string* preset) {
  const std::vector<std::string> lines = ReadLines(path);
  std::string preset_name = "default";
  std::vector<std::pair<size_t, std::pair<std::string, std::string>>> entries;
  for (size_t k = 0; k < lines.size(); ++k) {
    const std::string line = StringTrim(lines[k]);
    if (line.empty() || line[0] == '#') continue;
    const size_t equals = line.find('=');
    if (equals == std::string::npos) {
      ThrowError(path.string(), " line ", k + 1, ": expected '<name> = <value>', got '", line, "'");
    }
    const std::string name = StringTrim(line.substr(0, equals));
    const std::string value = StringTrim(line.substr(equals + 1));
    if (name == "preset") {
      preset_name = value;
    } else {
      entries.push_back({k + 1, {name, value}});
    }
  }
  InspectionDatasetOptions options;
  try {
    options = InspectionPreset(preset_name);
  } catch (const Error& error) {
    ThrowError(path.string(), ": ", error.what());
  }
  std::vector<InspectionParameter> parameters = InspectionParameters(&options);
  for (const auto& [line_number, entry] : entries) {
    const auto& [name, value] = entry;
    bool found = false;
    for (const InspectionParameter& parameter : parameters) {
      if (parameter.name != name) continue;
      found = true;
      if (!ParseValue(value, parameter.value)) {
        ThrowError(path.string(), " line ", line_number, ": '", value,
                   "' is not a valid value for ", name);
      }
    }
    if (!found)
      ThrowError(path.string(), " line ", line_number, ": unknown parameter '", name, "'");
  }
  if (preset) *preset = preset_name;
  return options;
}

}  // namespace anchorloc
