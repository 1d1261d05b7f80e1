#include "synthetic/inspection_dataset.h"

#include <cmath>
#include <fstream>

#include <glog/logging.h>

#include "image/png_io.h"
#include "scene/reconstruction_io.h"
#include "synthetic/inspection_parameters.h"
#include "synthetic/random.h"
#include "util/error.h"
#include "util/option_check.h"
#include "util/timer.h"

namespace anchorloc {
namespace fs = std::filesystem;
namespace {

// The presets' passes share the ring geometry; they differ in offsets,
// viewing direction, speed profile and jitter.
void SetDefaultPasses(InspectionDatasetOptions* options) {
  InspectionPassOptions& db1 = options->db1;
  db1.start_angle_deg = -25.0;
  db1.sweep_deg = 385.0;
  db1.radius_mm = 124.0;
  db1.height_mm = 36.0;
  db1.yaw_deg = 65.0;  // sideways onto the outer liner: parallax, little repetition in view
  db1.pitch_deg = 15.0;
  db1.yaw_wobble_deg = 12.0;
  db1.pitch_wobble_deg = 8.0;
  db1.roll_wobble_deg = 4.0;
  db1.speed_variation = 0.15;
  db1.jitter_mm = 0.03;
  db1.jitter_deg = 0.08;
  db1.exposure_s = 1.0 / 250.0;
  db1.exposure_samples = 4;

  InspectionPassOptions& db2 = options->db2;
  db2 = db1;
  db2.start_angle_deg = -20.0;
  db2.radius_mm = 138.0;
  db2.height_mm = 40.0;
  db2.yaw_deg = -65.0;  // sideways onto the inner liner
  db2.pitch_deg = 20.0;
  db2.initial_yaw_offset_deg = 120.0;  // looks at the port first
  db2.initial_turn_s = 3.0;

  InspectionPassOptions& query = options->query;
  query = db1;
  query.start_angle_deg = -22.0;
  query.sweep_deg = 380.0;
  query.radius_mm = 130.0;
  query.height_mm = 40.0;
  query.yaw_deg = 10.0;
  query.pitch_deg = 25.0;
  query.yaw_wobble_deg = 30.0;
  query.pitch_wobble_deg = 12.0;
  query.roll_wobble_deg = 10.0;
  query.speed_variation = 0.5;
  query.num_pauses = 3;
  query.pause_duration_s = 2.0;
  query.pause_look_deg = 45.0;
  query.jitter_mm = 0.2;
  query.jitter_deg = 0.5;
}

// The benchmark's query (--preset default) is the hard one the method exists
// for. It looks up at the dome (pitch 52 deg), where the identical swirlers
// fill the view and a single frame fits the wrong sector as well as its own,
// and it stops three times to turn 120 deg aside while tilting down to near
// the horizontal, and back: a pan wider than the 90 deg field of view that also
// leaves the dome overhead, without parallax, so no point of the new view can
// be triangulated from the query alone. At its first and last 3 s it tilts
// down to look at the port (pitch 12 deg at either end), so that its anchors
// see the insert point and not only the dome. The test preset keeps the milder
// query of SetDefaultPasses: its 80-frame passes are for exercising the chain
// in CI, not for making it fail.
void SetHardQuery(InspectionPassOptions* query) {
  query->pitch_deg = 52.0;
  query->pause_duration_s = 3.0;
  query->pause_look_deg = 120.0;
  query->pause_pitch_deg = -50.0;
  query->port_pitch_offset_deg = -40.0;
  query->jitter_mm = 0.1;  // half the hand shake, so that a stop is nearly a pure rotation
}

// Issue #16's stress (the test_dash and test_faint_dash presets): from 2 s
// into the query the probe moves three times as fast for `duration_s`, with
// a 0.08 s shutter sampled at 8 poses, and colmap finds no feature in most
// of those frames.
void SetDash(double duration_s, InspectionPassOptions* query) {
  query->dash_start_s = 2.0;
  query->dash_duration_s = duration_s;
  query->dash_speed_factor = 3.0;
  query->dash_exposure_s = 0.08;
  query->dash_exposure_samples = 8;
}

// test_faint_dash: no deposits or streaks, faint soot and metal noise, so
// that the 20 swirler copies differ only by faint noise (like the hidden
// pipe of identical segments of issue #16).
void SetFaintTexture(CombustorOptions* combustor) {
  combustor->deposit_density_per_cm2 = 0.0;
  combustor->soot_strength = 0.03;
  combustor->streak_strength = 0.0;
  combustor->texture_contrast = 0.08;
}

void SetRenderDefaults(RenderOptions* render) {
  render->supersampling = 2;
  render->light_power = 1.0;
  render->light_reference_distance_mm = 35.0;
  render->ambient = 0.03;
  render->background = 0.0;
  render->vignetting = 0.5;
  render->gamma = 2.2;
  render->noise_stddev = 2.0;
}

void WriteAnchorLabels(const std::vector<std::pair<std::string, bool>>& labels,
                       const fs::path& path) {
  std::ofstream file(path);
  if (!file) ThrowError(path.string(), ": cannot open for writing");
  for (const auto& [name, sees] : labels) file << name << ' ' << (sees ? 1 : 0) << '\n';
  if (!file.good()) ThrowError(path.string(), ": write failed");
}

}  // namespace

bool InspectionDatasetOptions::Check() const {
  CHECK_OPTION_GE(width, 16);
  CHECK_OPTION_GE(height, 16);
  CHECK_OPTION_GT(focal_length_ratio, 0.0);
  CHECK_OPTION_GT(radial_distortion, -1.0);
  CHECK_OPTION_GT(anchor_max_distance_mm, 0.0);
  CHECK_OPTION_NESTED(combustor);
  CHECK_OPTION_NESTED(db1);
  CHECK_OPTION_NESTED(db2);
  CHECK_OPTION_NESTED(query);
  CHECK_OPTION_NESTED(render);
  // With k < 0 the distorted radius r (1 + k r^2) peaks at r = 1 / sqrt(-3 k)
  // with value (2/3) / sqrt(-3 k); the corners must stay below (95% of) it.
  // (Neither side is NaN here: the rules above hold.)
  const double corner = std::hypot(0.5 * width, 0.5 * height) / (focal_length_ratio * width);
  CHECK_OPTION(radial_distortion >= 0.0 ||
                   corner <= 0.95 * (2.0 / 3.0) / std::sqrt(-3.0 * radial_distortion),
               radial_distortion,
               "be >= 0.0 or leave the image corners within 95% of the peak of r (1 + k r^2)");
  return true;
}

InspectionDatasetOptions InspectionPreset(const std::string& name) {
  InspectionDatasetOptions options;
  SetDefaultPasses(&options);
  SetRenderDefaults(&options.render);
  if (name == "default") {
    SetHardQuery(&options.query);
    return options;
  }
  if (name == "test" || name == "test_dash" || name == "test_faint_dash" ||
      name == "test_blurred_dash") {
    options.width = 320;
    options.height = 240;
    options.combustor.texel_mm = 0.15;
    for (InspectionPassOptions* pass : {&options.db1, &options.db2, &options.query}) {
      // Out 45 degrees (2.5 swirler sectors) and back: each pass ends where
      // the next begins, so the sequential matcher's seams join like places.
      pass->num_frames = 80;
      pass->frame_rate_hz = 15.0;
      pass->sweep_deg = 45.0;
      pass->out_and_back = 1;
      pass->wobble_cycles = 1.0;
    }
    options.query.num_pauses = 1;
    options.query.pause_duration_s = 1.5;
    options.db2.initial_turn_s = 1.5;
    if (name == "test") return options;
    SetDash(name == "test_faint_dash" ? 1.5 : 1.2, &options.query);
    if (name == "test_faint_dash") SetFaintTexture(&options.combustor);
    if (name == "test_blurred_dash") {
      // A stretch that tracking cannot hold but that still has features
      // (bridging's stress): 23 to 90 a frame, 15 to 40 verified matches
      // between neighbours, 0 to 30 with any reference image.
      options.query.dash_speed_factor = 2.0;
      options.query.dash_exposure_s = 0.04;
      options.query.dash_exposure_samples = 6;
    }
    return options;
  }
  ThrowError("unknown preset '", name,
             "' (known: test, test_dash, test_faint_dash, test_blurred_dash, default)");
}

const std::vector<std::string>& InspectionPassNames() {
  static const std::vector<std::string> names = {"db1", "db2", "query"};
  return names;
}

Camera MakeBorescopeCamera(const InspectionDatasetOptions& options, camera_t camera_id) {
  Camera camera =
      Camera::Create(camera_id, CameraModelId::kSimpleRadial,
                     options.focal_length_ratio * options.width, options.width, options.height);
  camera.params[3] = options.radial_distortion;
  return camera;
}

bool SeesInsertPoint(const CombustorScene& combustor, const Camera& camera,
                     const Rigid3d& cam_from_world, double max_distance_mm) {
  const Eigen::Vector3d eye = ProjectionCenter(cam_from_world);
  for (const Eigen::Vector3d& point : combustor.insert_point_ring) {
    if ((point - eye).norm() > max_distance_mm) continue;
    const Eigen::Vector3d point_in_cam = cam_from_world * point;
    if (point_in_cam.z() <= 0.0) continue;
    const Eigen::Vector2d pixel = camera.ImgFromCam(point_in_cam);
    if (pixel.x() < 0.0 || pixel.y() < 0.0 || pixel.x() >= camera.width ||
        pixel.y() >= camera.height) {
      continue;
    }
    // A point beyond the fold of a barrel model may land in the image too;
    // the ray through its pixel then points elsewhere.
    const Eigen::Vector3d ray = camera.CamRayFromImg(pixel);
    if (ray.dot(point_in_cam.normalized()) < 1.0 - 1e-9) continue;
    if (PointVisibleFrom(combustor.scene, eye, point, combustor.outer_liner)) return true;
  }
  return false;
}

InspectionDataset MakeInspectionDataset(const InspectionDatasetOptions& options) {
  ThrowIfInvalid(options, "InspectionDatasetOptions");
  InspectionDataset dataset;
  CombustorOptions combustor_options = options.combustor;
  combustor_options.seed = HashCombine(options.seed, 1);
  combustor_options.num_threads = options.render.num_threads;
  dataset.combustor = MakeCombustorScene(combustor_options);
  const std::vector<std::string>& names = InspectionPassNames();
  const InspectionPassOptions* pass_options[3] = {&options.db1, &options.db2, &options.query};
  for (size_t p = 0; p < names.size(); ++p) {
    const Camera camera = MakeBorescopeCamera(options, static_cast<camera_t>(p + 1));
    dataset.cameras.push_back(camera);
    dataset.ground_truth.AddCamera(camera);
    InspectionPassOptions pass = *pass_options[p];
    pass.seed = HashCombine(options.seed, 10 + p);
    dataset.passes.push_back(MakeInspectionPass(names[p], pass, combustor_options));
    RenderOptions render = options.render;
    render.seed = HashCombine(options.seed, 20 + p);
    dataset.render_options.push_back(render);
  }
  image_t image_id = 1;
  for (size_t p = 0; p < names.size(); ++p) {
    for (const SyntheticFrame& frame : dataset.passes[p]) {
      Image image;
      image.image_id = image_id++;
      image.name = frame.name;
      image.camera_id = dataset.cameras[p].camera_id;
      image.cam_from_world = frame.cam_from_world;
      dataset.ground_truth.AddImage(std::move(image));
      dataset.anchor_labels.emplace_back(
          frame.name, SeesInsertPoint(dataset.combustor, dataset.cameras[p], frame.cam_from_world,
                                      options.anchor_max_distance_mm));
    }
  }
  return dataset;
}

InspectionDataset WriteInspectionDataset(const InspectionDatasetOptions& options,
                                         const std::string& preset, const fs::path& output_dir) {
  Timer timer;
  InspectionDataset dataset = MakeInspectionDataset(options);
  LOG(INFO) << "scene built in " << timer.ElapsedSeconds() << " s";
  const std::vector<std::string>& names = InspectionPassNames();
  std::error_code error;
  for (const std::string& name : names) {
    fs::create_directories(output_dir / "images" / name, error);
    if (error) ThrowError((output_dir / "images" / name).string(), ": ", error.message());
  }
  fs::create_directories(output_dir / "ground_truth", error);
  if (error) ThrowError((output_dir / "ground_truth").string(), ": ", error.message());
  for (size_t p = 0; p < names.size(); ++p) {
    timer.Restart();
    const Renderer renderer(dataset.combustor.scene, dataset.cameras[p], dataset.render_options[p]);
    const std::vector<SyntheticFrame>& frames = dataset.passes[p];
    for (size_t k = 0; k < frames.size(); ++k) {
      const SyntheticFrame& frame = frames[k];
      const Bitmap bitmap = frame.exposure_cam_from_world.empty()
                                ? renderer.Render(frame.cam_from_world, k)
                                : renderer.Render(frame.exposure_cam_from_world, k);
      WritePng(bitmap, output_dir / "images" / frame.name);
    }
    LOG(INFO) << names[p] << ": " << frames.size() << " frames in " << timer.ElapsedSeconds()
              << " s";
  }
  WriteReconstructionText(dataset.ground_truth, output_dir / "ground_truth");
  WriteAnchorLabels(dataset.anchor_labels, output_dir / "anchor_labels.txt");
  const fs::path scene_path = output_dir / "scene.txt";
  std::ofstream scene_file(scene_path);
  scene_file << FormatSceneFile(options, preset);
  if (!scene_file.good()) ThrowError(scene_path.string(), ": write failed");
  return dataset;
}

}  // namespace anchorloc
