// Registers every frame of an inspection video in time order (docs/usage.md).
#include "exe/sequential_register.h"

int main(int argc, char** argv) { return anchorloc::RunSequentialRegister(argc, argv); }
