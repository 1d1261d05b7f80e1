// The anchor_detect command: trains the paper's CNN anchor classifier on
// hand-labelled reference frames and picks the anchor frames of a video
// (docs/anchor_detect.md). Torch-free header.
#pragma once

namespace anchorloc {

// anchor_detect train --image_path IMAGES --annotation_path LABELS --output_path MODEL
// anchor_detect predict --image_path IMAGES --model_path MODEL --image_list_path FRAMES
//                       --output_path ANCHORS_DIR
// predict writes ANCHORS_DIR/anchors.txt (the anchor_register input) and
// ANCHORS_DIR/scores.csv atomically. Returns 0 on success (or after -h),
// non-zero on error.
int RunAnchorDetect(int argc, char** argv);

}  // namespace anchorloc
