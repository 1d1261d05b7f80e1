// The evaluate_trajectory command: accuracy of estimated camera trajectories
// against a ground truth (docs/evaluate_trajectory.md).
#pragma once

namespace anchorloc {

// evaluate_trajectory --ground_truth_path GT --estimate_path E1 [...]: prints
// the results table to stdout and, with --output_path, writes the report
// folder atomically. Returns 0 on success (or after -h), non-zero on error.
int RunEvaluateTrajectory(int argc, char** argv);

}  // namespace anchorloc
