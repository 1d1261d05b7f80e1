// The video_register command (docs/video_register.md): from a video file or an
// image folder to a pose for every frame in one process: frames decoded, SIFT
// extracted as colmap does into a copy of the reference database, anchors
// detected (or listed) and registered against the place's reference images,
// then every frame registered in time order.
#pragma once

namespace anchorloc {

// video_register --reference_path REF --database_path REF_DB
//   --place_image_list_path PLACE (--video_path VIDEO | --image_path FRAMES)
//   (--anchor_model_path MODEL | --anchor_list_path ANCHORS) --output_path OUT
//   [--VideoRegistration.<option> ...] [--SiftExtraction.<option> ...]
//   [--AnchorDetector.<option> ...] [--AnchorRegistration.<option> ...]
//   [--SequentialRegistration.<option> ...]. Returns 0 on success (or after
// -h), non-zero on error.
int RunVideoRegister(int argc, char** argv);

}  // namespace anchorloc
