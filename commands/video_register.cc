// Localizes every frame of a video file or an image folder in one process
// (docs/video_register.md).
#include "exe/video_register.h"

int main(int argc, char** argv) { return anchorloc::RunVideoRegister(argc, argv); }
