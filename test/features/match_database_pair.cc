// Times MatchDescriptors on one image pair of a COLMAP database and compares
// the result with the raw matches colmap stored for the pair (if any).
// Used by scripts/benchmark_matching.sh; not a test.
//
// Usage: features_match_database_pair <database.db> <image_name1> <image_name2>
//            [num_threads=1] [repetitions=5]
// Prints "key value" lines: kernels_isa, descriptors, ours_ms (median), ours_matches,
// colmap_matches, colmap_in_ours, colmap_in_ours_ratio.
#include <algorithm>
#include <iostream>
#include <set>
#include <string>
#include <vector>

#include "features/matching.h"
#include "features/matching_kernels.h"
#include "scene/database.h"
#include "util/error.h"
#include "util/timer.h"

int main(int argc, char** argv) {
  using namespace anchorloc;
  if (argc < 4) {
    std::cerr << "usage: " << argv[0]
              << " <database.db> <image_name1> <image_name2> [num_threads] [repetitions]\n";
    return 2;
  }
  try {
    const Database database(argv[1]);
    const std::optional<DatabaseImage> image1 = database.ReadImageWithName(argv[2]);
    const std::optional<DatabaseImage> image2 = database.ReadImageWithName(argv[3]);
    if (!image1 || !image2) {
      ThrowError(argv[1], ": image ", image1 ? argv[3] : argv[2], " not found");
    }
    const FeatureDescriptors descriptors1 = database.ReadDescriptors(image1->image_id);
    const FeatureDescriptors descriptors2 = database.ReadDescriptors(image2->image_id);
    FeatureMatchingOptions options;
    options.num_threads = argc > 4 ? std::stoi(argv[4]) : 1;
    const int repetitions = std::max(1, argc > 5 ? std::stoi(argv[5]) : 5);

    std::vector<double> times_ms;
    std::vector<FeatureMatch> matches;
    for (int r = 0; r < repetitions; ++r) {
      const Timer timer;
      matches = MatchDescriptors(descriptors1, descriptors2, options);
      times_ms.push_back(timer.ElapsedMilliseconds());
    }
    std::sort(times_ms.begin(), times_ms.end());
    std::cout << "kernels_isa " << MatchingKernelsIsa() << "\n"
              << "descriptors " << descriptors1.rows() << " " << descriptors2.rows() << "\n"
              << "ours_ms " << times_ms[times_ms.size() / 2] << "\n"
              << "ours_matches " << matches.size() << "\n";

    if (database.ExistsMatches(image1->image_id, image2->image_id)) {
      std::set<std::pair<point2D_t, point2D_t>> ours;
      for (const FeatureMatch& match : matches) {
        ours.emplace(match.point2D_idx1, match.point2D_idx2);
      }
      const FeatureMatches colmap = database.ReadMatches(image1->image_id, image2->image_id);
      size_t num_shared = 0;
      for (Eigen::Index i = 0; i < colmap.rows(); ++i) {
        num_shared += ours.count({colmap(i, 0), colmap(i, 1)});
      }
      std::cout << "colmap_matches " << colmap.rows() << "\n"
                << "colmap_in_ours " << num_shared << "\n"
                << "colmap_in_ours_ratio "
                << (colmap.rows() > 0 ? static_cast<double>(num_shared) / colmap.rows() : 1.0)
                << "\n";
    }
  } catch (const std::exception& error) {
    std::cerr << "ERROR: " << error.what() << "\n";
    return 1;
  }
  return 0;
}
