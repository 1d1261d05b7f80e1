#include "features/visual_vocabulary.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>

#include "util/error.h"
#include "util/option_check.h"

namespace anchorloc {

bool VisualVocabularyOptions::Check() const {
  CHECK_OPTION_GE(branching, 2);
  CHECK_OPTION_GE(depth, 1);
  CHECK_OPTION_LE(depth, 7);
  CHECK_OPTION_GE(max_num_training_descriptors, 1);
  CHECK_OPTION_GE(num_iterations, 1);
  return true;
}

namespace {

using Points = Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
using Centres = Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

// The nearest centre (L2) of each of `points`' rows, from their products
// with the centres and the centres' squared norms.
void AssignNearest(const Points& points, const Centres& centres, const Eigen::VectorXf& norms2,
                   std::vector<int>* assignment) {
  const Eigen::MatrixXf products = points * centres.transpose();
  assignment->resize(static_cast<size_t>(points.rows()));
  for (Eigen::Index i = 0; i < points.rows(); ++i) {
    // |p - c|^2 = |p|^2 - 2 p.c + |c|^2; |p|^2 is the same for every c.
    Eigen::Index best = 0;
    (norms2.transpose() - 2.0f * products.row(i)).minCoeff(&best);
    (*assignment)[static_cast<size_t>(i)] = static_cast<int>(best);
  }
}

// Lloyd's k-means of `points` into at most `k` clusters, started from k
// distinct points drawn with `rng`; a cluster left empty keeps its centre.
Centres KMeans(const Points& points, int k, int num_iterations, std::mt19937_64* rng,
               std::vector<int>* assignment) {
  std::vector<Eigen::Index> order(static_cast<size_t>(points.rows()));
  for (size_t i = 0; i < order.size(); ++i) order[i] = static_cast<Eigen::Index>(i);
  std::shuffle(order.begin(), order.end(), *rng);
  std::vector<Eigen::Index> seeds;
  for (const Eigen::Index i : order) {
    if (static_cast<int>(seeds.size()) == k) break;
    if (std::none_of(seeds.begin(), seeds.end(),
                     [&](Eigen::Index s) { return points.row(s) == points.row(i); })) {
      seeds.push_back(i);
    }
  }
  Centres centres(static_cast<Eigen::Index>(seeds.size()), 128);
  for (size_t c = 0; c < seeds.size(); ++c) centres.row(c) = points.row(seeds[c]);
  for (int iteration = 0; iteration <= num_iterations; ++iteration) {
    const Eigen::VectorXf norms2 = centres.rowwise().squaredNorm();
    AssignNearest(points, centres, norms2, assignment);
    if (iteration == num_iterations) break;
    Centres sums = Centres::Zero(centres.rows(), 128);
    std::vector<int> counts(static_cast<size_t>(centres.rows()), 0);
    for (Eigen::Index i = 0; i < points.rows(); ++i) {
      const int c = (*assignment)[static_cast<size_t>(i)];
      sums.row(c) += points.row(i);
      ++counts[static_cast<size_t>(c)];
    }
    for (Eigen::Index c = 0; c < centres.rows(); ++c) {
      if (counts[c] > 0) centres.row(c) = sums.row(c) / static_cast<float>(counts[c]);
    }
  }
  return centres;
}

}  // namespace

VisualVocabulary VisualVocabulary::Train(const std::vector<const FeatureDescriptors*>& images,
                                         const VisualVocabularyOptions& options) {
  ThrowIfInvalid(options, "VisualVocabulary options");
  size_t total = 0;
  for (const FeatureDescriptors* descriptors : images) {
    if (descriptors->rows() > 0 && descriptors->cols() != 128) {
      ThrowError("VisualVocabulary: descriptors must have 128 columns, got ", descriptors->cols());
    }
    total += static_cast<size_t>(descriptors->rows());
  }
  if (total == 0) ThrowError("VisualVocabulary: no descriptors to train on");
  // Every stride-th descriptor, over all images in turn.
  const size_t budget = static_cast<size_t>(options.max_num_training_descriptors);
  const size_t stride = (total + budget - 1) / budget;
  Points points((total + stride - 1) / stride, 128);
  Eigen::Index row = 0;
  size_t position = 0;
  for (const FeatureDescriptors* descriptors : images) {
    for (Eigen::Index r = 0; r < descriptors->rows(); ++r, ++position) {
      if (position % stride == 0 && row < points.rows()) {
        points.row(row++) = descriptors->row(r).cast<float>();
      }
    }
  }
  points.conservativeResize(row, 128);

  VisualVocabulary vocabulary;
  std::mt19937_64 rng(options.seed);
  // Breadth first: a node, its training points and its level.
  struct Pending {
    int node;
    Points points;
    int level;
  };
  vocabulary.nodes_.emplace_back();
  std::vector<Pending> queue;
  queue.push_back({0, std::move(points), 0});
  for (size_t q = 0; q < queue.size(); ++q) {
    const int node = queue[q].node;
    const int level = queue[q].level;
    std::vector<int> assignment;
    Centres centres =
        KMeans(queue[q].points, options.branching, options.num_iterations, &rng, &assignment);
    std::vector<Eigen::Index> sizes(static_cast<size_t>(centres.rows()), 0);
    for (const int c : assignment) ++sizes[static_cast<size_t>(c)];
    std::vector<Points> members(static_cast<size_t>(centres.rows()));
    for (size_t c = 0; c < members.size(); ++c) members[c].resize(sizes[c], 128);
    std::vector<Eigen::Index> filled(members.size(), 0);
    for (size_t i = 0; i < assignment.size(); ++i) {
      const size_t c = static_cast<size_t>(assignment[i]);
      members[c].row(filled[c]++) = queue[q].points.row(static_cast<Eigen::Index>(i));
    }
    queue[q].points.resize(0, 128);
    Node& current = vocabulary.nodes_[static_cast<size_t>(node)];
    current.norms2 = centres.rowwise().squaredNorm();
    current.centres = std::move(centres);
    for (size_t c = 0; c < members.size(); ++c) {
      if (level + 1 == options.depth || members[c].rows() <= options.branching) {
        vocabulary.nodes_[static_cast<size_t>(node)].children.push_back(-1 -
                                                                        vocabulary.num_words_++);
      } else {
        const int child = static_cast<int>(vocabulary.nodes_.size());
        vocabulary.nodes_[static_cast<size_t>(node)].children.push_back(child);
        vocabulary.nodes_.emplace_back();
        queue.push_back({child, std::move(members[c]), level + 1});
      }
    }
  }
  return vocabulary;
}

std::vector<int> VisualVocabulary::Quantize(const FeatureDescriptors& descriptors) const {
  std::vector<int> words(static_cast<size_t>(descriptors.rows()));
  for (Eigen::Index r = 0; r < descriptors.rows(); ++r) {
    const Eigen::RowVectorXf point = descriptors.row(r).cast<float>();
    int node = 0;
    while (true) {
      const Node& current = nodes_[static_cast<size_t>(node)];
      Eigen::Index best = 0;
      (current.norms2.transpose() - 2.0f * point * current.centres.transpose()).minCoeff(&best);
      const int child = current.children[static_cast<size_t>(best)];
      if (child < 0) {
        words[static_cast<size_t>(r)] = -1 - child;
        break;
      }
      node = child;
    }
  }
  return words;
}

void ImageRetrieval::Add(image_t image_id, const std::vector<int>& words) {
  if (finalized_) ThrowError("ImageRetrieval: Add after Finalize");
  std::unordered_map<int, int> counts;
  for (const int word : words) ++counts[word];
  const size_t index = image_ids_.size();
  image_ids_.push_back(image_id);
  for (const auto& [word, count] : counts) inverted_[word].emplace_back(index, count);
}

void ImageRetrieval::Finalize() {
  norms_.assign(image_ids_.size(), 0.0);
  for (const auto& [word, postings] : inverted_) {
    const double idf =
        std::log(static_cast<double>(image_ids_.size()) / static_cast<double>(postings.size()));
    idf_[word] = idf;
    for (const auto& [index, count] : postings) norms_[index] += std::pow(count * idf, 2);
  }
  for (double& norm : norms_) norm = std::sqrt(norm);
  finalized_ = true;
}

std::vector<std::pair<image_t, double>> ImageRetrieval::Query(const std::vector<int>& words,
                                                              size_t max_num) const {
  if (!finalized_) ThrowError("ImageRetrieval: Query before Finalize");
  std::unordered_map<int, int> counts;
  for (const int word : words) ++counts[word];
  std::vector<double> scores(image_ids_.size(), 0.0);
  double query_norm = 0.0;
  for (const auto& [word, count] : counts) {
    const auto idf = idf_.find(word);
    if (idf == idf_.end()) continue;
    const double weight = count * idf->second;
    query_norm += weight * weight;
    for (const auto& [index, image_count] : inverted_.at(word)) {
      scores[index] += weight * image_count * idf->second;
    }
  }
  query_norm = std::sqrt(query_norm);
  std::vector<std::pair<image_t, double>> ranked;
  for (size_t i = 0; i < scores.size(); ++i) {
    if (scores[i] > 0.0 && norms_[i] > 0.0 && query_norm > 0.0) {
      ranked.emplace_back(image_ids_[i], scores[i] / (norms_[i] * query_norm));
    }
  }
  std::sort(ranked.begin(), ranked.end(), [](const auto& a, const auto& b) {
    return a.second != b.second ? a.second > b.second : a.first < b.first;
  });
  if (ranked.size() > max_num) ranked.resize(max_num);
  return ranked;
}

}  // namespace anchorloc
