// Renders the borescope inspection benchmark with exact ground truth.
#include "exe/synthesize_inspection.h"

int main(int argc, char** argv) { return anchorloc::RunSynthesizeInspection(argc, argv); }
