// Retrieval lists: for each query image, reference images ranked by a
// retrieval system. Read from the output of `colmap vocab_tree_retriever`
// ("Querying for image NAME [i/n] in t s" followed by
// "  image_id=ID, image_name=NAME, score=S" lines, best first) or from a pair
// list ("query_name reference_name" a line, as colmap's matches_importer
// --match_type pairs reads).
#pragma once

#include <filesystem>
#include <map>
#include <string>
#include <vector>

namespace anchorloc {

// Query name -> retrieved image names in file order. Blank lines and '#'
// comments are skipped; other colmap output lines (progress, timing) are
// ignored. Throws anchorloc::Error naming the file and line for an
// image_name= line before any query, or a malformed pair line.
std::map<std::string, std::vector<std::string>> ReadRetrievalList(
    const std::filesystem::path& path);

}  // namespace anchorloc
