// Retrieval candidates of a frame, shared by sequential and single-image
// registration: the reference images a retrieval list ranks for it, else its
// database partners by decreasing verified inlier count (Taira et al.,
// Sec. 2.2: "20 best database images via image retrieval").
#pragma once

#include <filesystem>
#include <map>
#include <unordered_set>
#include <vector>

#include "scene/database.h"
#include "sfm/pair_index.h"
#include "util/types.h"

namespace anchorloc {

// Up to max_num reference images (members of reference_ids) for image_id,
// best first: from retrieval[image_id] if the map has the image, otherwise
// from the database partners in `pairs`.
std::vector<image_t> RetrievalCandidates(image_t image_id, const VerifiedPairIndex& pairs,
                                         const std::map<image_t, std::vector<image_t>>& retrieval,
                                         const std::unordered_set<image_t>& reference_ids,
                                         size_t max_num);

// Reads a retrieval list (sfm/retrieval_list.h) and maps its names to the
// database's image ids; queries and retrieved images the database lacks are
// skipped. Throws anchorloc::Error like ReadRetrievalList.
std::map<image_t, std::vector<image_t>> ReadRetrievalListIds(const std::filesystem::path& path,
                                                             const Database& database);

}  // namespace anchorloc
