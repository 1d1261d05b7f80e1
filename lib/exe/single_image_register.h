// The single_image_register command (docs/usage.md): the paper's
// single-image baseline; registers every frame on its own into a reference
// (or augmented) model and writes the same outputs as sequential_register.
#pragma once

namespace anchorloc {

// single_image_register --database_path D --input_path MODEL --output_path
// OUT [--image_list_path FRAMES] [--retrieval_list_path LIST]
// [--SingleImageRegistration.<option> ...]. Returns 0 on success (or after
// -h), non-zero on error.
int RunSingleImageRegister(int argc, char** argv);

}  // namespace anchorloc
