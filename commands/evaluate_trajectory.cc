// Accuracy of estimated camera trajectories against a ground truth.
#include "exe/evaluate_trajectory.h"

int main(int argc, char** argv) { return anchorloc::RunEvaluateTrajectory(argc, argv); }
