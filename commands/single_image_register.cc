// The single-image baseline: registers each frame on its own (docs/usage.md).
#include "exe/single_image_register.h"

int main(int argc, char** argv) { return anchorloc::RunSingleImageRegister(argc, argv); }
