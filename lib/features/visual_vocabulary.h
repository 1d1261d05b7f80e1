// Image retrieval in process: a vocabulary tree of SIFT descriptors
// (hierarchical k-means) and a tf-idf inverted file scored by the cosine of
// the images' word vectors (D. Nister and H. Stewenius, "Scalable Recognition
// with a Vocabulary Tree", CVPR 2006; J. Sivic and A. Zisserman, "Video
// Google", ICCV 2003). video_register trains one on the reference's
// descriptors and ranks the reference images for each frame, where the
// stock chain runs colmap's vocab_tree_retriever.
#pragma once

#include <cstdint>
#include <unordered_map>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include "scene/feature_types.h"
#include "util/types.h"

namespace anchorloc {

struct VisualVocabularyOptions {
  // Children of each node and levels: up to branching^depth words.
  int branching = 10;
  int depth = 4;
  // Descriptors drawn (evenly over the images) to train on, at most.
  int max_num_training_descriptors = 200000;
  // Lloyd iterations of each node's k-means.
  int num_iterations = 8;
  uint64_t seed = 1;
  bool Check() const;
};

// A vocabulary tree: a descriptor's word is the leaf reached by taking the
// nearest child centre (L2) at every level.
class VisualVocabulary {
 public:
  // Trains on the descriptors of the images (128 columns each). Throws
  // anchorloc::Error for invalid options or no descriptor.
  static VisualVocabulary Train(const std::vector<const FeatureDescriptors*>& images,
                                const VisualVocabularyOptions& options);

  // The word of each descriptor row.
  std::vector<int> Quantize(const FeatureDescriptors& descriptors) const;
  int num_words() const { return num_words_; }

 private:
  using Centres = Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
  struct Node {
    Centres centres;            // of the children, a row each
    Eigen::VectorXf norms2;     // their squared norms
    std::vector<int> children;  // node index, or -1 - word for a leaf
  };
  std::vector<Node> nodes_;  // nodes_[0] is the root
  int num_words_ = 0;
};

// Images indexed by their words; a query ranks them by the cosine of their
// tf-idf vectors (idf = ln(images / images with the word)).
class ImageRetrieval {
 public:
  // Indexes an image; throws anchorloc::Error after Finalize.
  void Add(image_t image_id, const std::vector<int>& words);
  // Computes the idf weights and the images' norms; Query needs it.
  void Finalize();
  // The up to max_num indexed images most similar to `words`, best first
  // (ties by image id), with their scores in (0, 1]. Throws before Finalize.
  std::vector<std::pair<image_t, double>> Query(const std::vector<int>& words,
                                                size_t max_num) const;
  size_t num_images() const { return image_ids_.size(); }

 private:
  std::vector<image_t> image_ids_;
  // word -> (image index, count)
  std::unordered_map<int, std::vector<std::pair<size_t, int>>> inverted_;
  std::unordered_map<int, double> idf_;
  std::vector<double> norms_;  // of each image's tf-idf vector
  bool finalized_ = false;
};

}  // namespace anchorloc
