// Trains the CNN anchor detector and detects the anchor frames of a video.
#include "exe/anchor_detect.h"

int main(int argc, char** argv) { return anchorloc::RunAnchorDetect(argc, argv); }
