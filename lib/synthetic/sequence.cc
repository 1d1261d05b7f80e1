#include "synthetic/sequence.h"

#include "image/png_io.h"
#include "scene/reconstruction_io.h"
#include "util/error.h"

namespace anchorloc {
namespace fs = std::filesystem;

Reconstruction MakeGroundTruth(const Camera& camera, const std::vector<SyntheticFrame>& frames) {
  if (camera.camera_id == kInvalidCameraId) ThrowError("MakeGroundTruth: camera has no id");
  Reconstruction reconstruction;
  reconstruction.AddCamera(camera);
  image_t image_id = 1;
  for (const SyntheticFrame& frame : frames) {
    Image image;
    image.image_id = image_id++;
    image.name = frame.name;
    image.camera_id = camera.camera_id;
    image.cam_from_world = frame.cam_from_world;
    reconstruction.AddImage(std::move(image));
  }
  return reconstruction;
}

Reconstruction RenderSequence(const SyntheticScene& scene, const Camera& camera,
                              const std::vector<SyntheticFrame>& frames,
                              const RenderOptions& options, const fs::path& output_dir) {
  const fs::path image_dir = output_dir / "images";
  const fs::path truth_dir = output_dir / "ground_truth";
  std::error_code error;
  fs::create_directories(image_dir, error);
  if (error) ThrowError(image_dir.string(), ": cannot create folder: ", error.message());
  fs::create_directories(truth_dir, error);
  if (error) ThrowError(truth_dir.string(), ": cannot create folder: ", error.message());

  Reconstruction ground_truth = MakeGroundTruth(camera, frames);
  const Renderer renderer(scene, camera, options);
  for (size_t k = 0; k < frames.size(); ++k) {
    const SyntheticFrame& frame = frames[k];
    const Bitmap bitmap = frame.exposure_cam_from_world.empty()
                              ? renderer.Render(frame.cam_from_world, k)
                              : renderer.Render(frame.exposure_cam_from_world, k);
    WritePng(bitmap, image_dir / frame.name);
  }
  WriteReconstructionText(ground_truth, truth_dir);
  return ground_truth;
}

}  // namespace anchorloc
