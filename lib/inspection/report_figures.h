// The inspection report's static figures (PNG, for scripts and e-mail).
#pragma once

#include <filesystem>

#include "inspection/report_data.h"

namespace anchorloc {

// A top view (along the ring's axis, or onto the points' main plane) of the
// reference points (grey), reference cameras (blue), the trajectory coloured
// by inliers and the marks (red, labelled).
void WriteOverviewFigure(const ReportData& data, const std::filesystem::path& path);

// Every frame in time order: a strip coloured by how it was registered
// (failed red) above its inliers.
void WriteTimelineFigure(const ReportData& data, const std::filesystem::path& path);

// The coverage map: each panel's patches, seen green, unseen red and
// numbered by region, no surface white.
void WriteCoverageFigure(const ReportData& data, const std::filesystem::path& path);

}  // namespace anchorloc
