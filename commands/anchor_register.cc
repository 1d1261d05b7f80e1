// Registers anchor frames to a reference model (docs/usage.md).
#include "exe/anchor_register.h"

int main(int argc, char** argv) { return anchorloc::RunAnchorRegister(argc, argv); }
