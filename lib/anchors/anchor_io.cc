#include "anchors/anchor_io.h"

#include <algorithm>
#include <cstdio>
#include <fstream>
#include <numeric>
#include <unordered_map>

#include "util/error.h"
#include "util/file.h"
#include "util/string.h"

namespace anchorloc {
namespace fs = std::filesystem;
namespace {

bool HasWhitespace(const std::string& text) {
  return text.find_first_of(" \t\r\n\v\f") != std::string::npos;
}

void CheckWritten(const std::ofstream& stream, const fs::path& path) {
  if (!stream) ThrowError(path.string(), ": write failed");
}

}  // namespace

std::vector<AnchorLabel> ReadAnchorLabels(const fs::path& path) {
  RequireFile(path, "anchor labels");
  const std::vector<std::string> lines = ReadLines(path);
  std::vector<AnchorLabel> labels;
  std::unordered_map<std::string, size_t> first_line;
  for (size_t index = 0; index < lines.size(); ++index) {
    const std::string line = StringTrim(lines[index]);
    if (line.empty() || line[0] == '#') continue;
    const std::vector<std::string> fields = SplitWhitespace(line);
    if (fields.size() != 2 || (fields[1] != "0" && fields[1] != "1")) {
      ThrowError(path.string(), ": line ", index + 1, ": expected 'image_name 0|1', got '", line,
                 "'");
    }
    const auto [it, inserted] = first_line.emplace(fields[0], index + 1);
    if (!inserted) {
      ThrowError(path.string(), ": line ", index + 1, ": image '", fields[0],
                 "' already labelled on line ", it->second);
    }
    labels.push_back({fields[0], fields[1] == "1"});
  }
  return labels;
}

void WriteAnchorScores(const std::vector<std::string>& names, const std::vector<float>& scores,
                       const fs::path& path) {
  if (names.size() != scores.size()) {
    ThrowError(path.string(), ": ", names.size(), " names but ", scores.size(), " scores");
  }
  std::ofstream stream(path);
  if (!stream) ThrowError(path.string(), ": cannot open for writing");
  stream << "name,score\n";
  char buffer[64];
  for (size_t i = 0; i < names.size(); ++i) {
    if (names[i].find(',') != std::string::npos || HasWhitespace(names[i])) {
      ThrowError(path.string(), ": image name '", names[i], "' contains ',' or whitespace");
    }
    std::snprintf(buffer, sizeof(buffer), "%.9g", scores[i]);
    stream << names[i] << ',' << buffer << '\n';
  }
  CheckWritten(stream, path);
}

void ReadAnchorScores(const fs::path& path, std::vector<std::string>* names,
                      std::vector<float>* scores) {
  RequireFile(path, "anchor scores");
  const std::vector<std::string> lines = ReadLines(path);
  if (lines.empty() || StringTrim(lines[0]) != "name,score") {
    ThrowError(path.string(), ": line 1: expected the header 'name,score'");
  }
  names->clear();
  scores->clear();
  for (size_t index = 1; index < lines.size(); ++index) {
    const std::string line = StringTrim(lines[index]);
    if (line.empty()) continue;
    const std::vector<std::string> fields = StringSplit(line, ",");
    size_t consumed = 0;
    float score = 0.0f;
    try {
      if (fields.size() == 2) score = std::stof(fields[1], &consumed);
    } catch (const std::exception&) {
      consumed = 0;
    }
    if (fields.size() != 2 || fields[0].empty() || consumed == 0 || consumed != fields[1].size()) {
      ThrowError(path.string(), ": line ", index + 1, ": expected 'name,score', got '", line, "'");
    }
    names->push_back(fields[0]);
    scores->push_back(score);
  }
}

std::vector<float> TemporalSupport(const std::vector<float>& scores, int radius) {
  if (radius < 0) ThrowError("TemporalSupport: radius ", radius, " < 0");
  std::vector<float> support(scores.size());
  const size_t r = static_cast<size_t>(radius);
  for (size_t i = 0; i < scores.size(); ++i) {
    const size_t begin = i > r ? i - r : 0;
    const size_t end = std::min(scores.size(), i + r + 1);
    support[i] = *std::max_element(scores.begin() + begin, scores.begin() + end);
  }
  return support;
}

std::vector<size_t> TopScoringIndices(const std::vector<float>& scores, int num_anchors,
                                      int radius) {
  const std::vector<float> support = TemporalSupport(scores, radius);
  std::vector<size_t> order(scores.size());
  std::iota(order.begin(), order.end(), size_t{0});
  std::stable_sort(order.begin(), order.end(), [&](size_t a, size_t b) {
    if (support[a] != support[b]) return support[a] > support[b];
    return scores[a] > scores[b];
  });
  order.resize(std::min(order.size(), static_cast<size_t>(std::max(num_anchors, 0))));
  return order;
}

void WriteAnchorList(const std::vector<std::string>& names, const fs::path& path) {
  std::ofstream stream(path);
  if (!stream) ThrowError(path.string(), ": cannot open for writing");
  for (const std::string& name : names) {
    if (name.empty() || HasWhitespace(name)) {
      ThrowError(path.string(), ": image name '", name, "' is empty or contains whitespace");
    }
    stream << name << '\n';
  }
  CheckWritten(stream, path);
}

}  // namespace anchorloc
