#include "sfm/retrieval_candidates.h"

#include <string>
#include <unordered_map>

#include "sfm/retrieval_list.h"

namespace anchorloc {

std::vector<image_t> RetrievalCandidates(image_t image_id, const VerifiedPairIndex& pairs,
                                         const std::map<image_t, std::vector<image_t>>& retrieval,
                                         const std::unordered_set<image_t>& reference_ids,
                                         size_t max_num) {
  std::vector<image_t> candidates;
  auto consider = [&](image_t other) {
    if (candidates.size() >= max_num) return false;
    if (reference_ids.count(other) > 0) candidates.push_back(other);
    return true;
  };
  const auto listed = retrieval.find(image_id);
  if (listed != retrieval.end()) {
    for (const image_t other : listed->second) {
      if (!consider(other)) break;
    }
  } else {
    for (const PairPartner& partner : pairs.Partners(image_id)) {
      if (!consider(partner.image_id)) break;
    }
  }
  return candidates;
}

std::map<image_t, std::vector<image_t>> ReadRetrievalListIds(const std::filesystem::path& path,
                                                             const Database& database) {
  std::unordered_map<std::string, image_t> id_of;
  for (const DatabaseImage& image : database.ReadAllImages()) {
    id_of.emplace(image.name, image.image_id);
  }
  std::map<image_t, std::vector<image_t>> retrieval;
  for (const auto& [query, names] : ReadRetrievalList(path)) {
    const auto query_id = id_of.find(query);
    if (query_id == id_of.end()) continue;
    std::vector<image_t>& ids = retrieval[query_id->second];
    for (const std::string& name : names) {
      const auto it = id_of.find(name);
      if (it != id_of.end()) ids.push_back(it->second);
    }
  }
  return retrieval;
}

}  // namespace anchorloc
