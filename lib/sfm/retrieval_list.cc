#include "sfm/retrieval_list.h"

#include "util/error.h"
#include "util/file.h"
#include "util/string.h"

namespace anchorloc {

std::map<std::string, std::vector<std::string>> ReadRetrievalList(
    const std::filesystem::path& path) {
  std::map<std::string, std::vector<std::string>> lists;
  const std::vector<std::string> lines = ReadLines(path);
  // colmap's output also holds progress lines; a pair list must be clean.
  bool retriever_output = false;
  for (const std::string& line : lines) {
    retriever_output =
        retriever_output || StringStartsWith(StringTrim(line), "Querying for image ");
  }
  std::string query;  // of the current vocab_tree_retriever block
  for (size_t i = 0; i < lines.size(); ++i) {
    const std::string line = StringTrim(lines[i]);
    if (line.empty() || line[0] == '#') continue;
    if (retriever_output) {
      if (StringStartsWith(line, "Querying for image ")) {
        const std::vector<std::string> fields = SplitWhitespace(line);
        if (fields.size() < 4) {
          ThrowError(path.string(), ":", i + 1, ": no image name in '", line, "'");
        }
        query = fields[3];
        lists[query];
        continue;
      }
      const size_t name_at = line.find("image_name=");
      if (!StringStartsWith(line, "image_id=") || name_at == std::string::npos) continue;
      if (query.empty()) {
        ThrowError(path.string(), ":", i + 1,
                   ": a retrieved image before any 'Querying for image' line");
      }
      std::string name = line.substr(name_at + 11);
      const size_t comma = name.find(',');
      if (comma != std::string::npos) name.resize(comma);
      lists[query].push_back(StringTrim(name));
      continue;
    }
    const std::vector<std::string> fields = SplitWhitespace(line);
    if (fields.size() != 2) {
      ThrowError(path.string(), ":", i + 1,
                 ": expected 'query_name reference_name' (or colmap "
                 "vocab_tree_retriever output), got '",
                 line, "'");
    }
    lists[fields[0]].push_back(fields[1]);
  }
  return lists;
}

}  // namespace anchorloc
