// Places defects marked in registered frames on the part.
#include "exe/locate_points.h"

int main(int argc, char** argv) { return anchorloc::RunLocatePoints(argc, argv); }
