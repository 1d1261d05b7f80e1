// The synthesize_inspection command: renders the borescope inspection
// benchmark (an annular combustion chamber, two reference passes and a query
// pass) with exact ground truth (docs/benchmark.md).
#pragma once

namespace anchorloc {

// synthesize_inspection --output_path OUT [--preset test|default]
// [--scene_path OUT/scene.txt] [--num_frames N] [--Section.field value ...]:
// writes OUT/images/{db1,db2,query}/, OUT/ground_truth/, OUT/anchor_labels.txt
// and OUT/scene.txt (with --Marks.num_labels, OUT/marks.txt and
// OUT/ground_truth/marks.txt). Returns 0 on success (or after -h), non-zero
// on error.
int RunSynthesizeInspection(int argc, char** argv);

}  // namespace anchorloc
