// Recall of image retrieval against the ground truth: ours (a vocabulary
// tree trained on the reference images' descriptors, tf-idf; features/
// visual_vocabulary.h) and colmap's vocab_tree_retriever (its printed
// output), on the same database. Used by scripts/benchmark_retrieval.sh;
// not a test.
//
// Usage: features_retrieval_recall <database.db> <ground_truth model> <query list>
//            <colmap retrieval output> <num_images> <radius_steps> [branching depth]
// A reference image is relevant to a query frame if its camera centre is
// within radius_steps times the reference's median step (between reference
// images in name order, in the truth) of the frame's true centre and its
// optical axis within 30 degrees of the frame's. Prints "key value" lines:
// radius, queries, answerable (frames with a relevant reference image),
// words, train_s, index_s, query_ms (per frame), and per method (ours,
// colmap), over the answerable frames: recall (share with a relevant image
// among the first num_images), top1 (the first one relevant), relevant (mean
// relevant among them).
#include <algorithm>
#include <cmath>
#include <fstream>
#include <iostream>
#include <map>
#include <set>
#include <string>
#include <vector>

#include "eval/trajectory_io.h"
#include "features/visual_vocabulary.h"
#include "scene/database.h"
#include "scene/reconstruction_io.h"
#include "sfm/motion_model.h"
#include "util/error.h"
#include "util/timer.h"

namespace {
using namespace anchorloc;

struct Score {
  double recall = 0.0, top1 = 0.0, relevant = 0.0;
};

Eigen::Vector3d Axis(const Rigid3d& cam_from_world) {
  return cam_from_world.rotation.conjugate() * Eigen::Vector3d::UnitZ();
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 7) {
    std::cerr << "usage: " << argv[0]
              << " <database.db> <ground_truth> <query_list> <colmap_retrieval> <num_images>"
                 " <radius_steps> [branching depth]\n";
    return 2;
  }
  try {
    const Database database(argv[1]);
    const Reconstruction truth = ReadReconstruction(argv[2]);
    const std::vector<std::string> queries = ReadImageList(argv[3]);
    const size_t num_images = static_cast<size_t>(std::stoi(argv[5]));
    const double radius_steps = std::stod(argv[6]);
    VisualVocabularyOptions options;
    if (argc > 8) {
      options.branching = std::stoi(argv[7]);
      options.depth = std::stoi(argv[8]);
    }
    const std::set<std::string> query_set(queries.begin(), queries.end());
    std::vector<DatabaseImage> reference;
    std::map<std::string, DatabaseImage> query_images;
    for (const DatabaseImage& image : database.ReadAllImages()) {
      if (query_set.count(image.name) > 0) {
        query_images[image.name] = image;
      } else if (truth.FindImageWithName(image.name) != nullptr) {
        reference.push_back(image);
      }
    }
    std::vector<Rigid3d> in_order;
    {
      std::vector<std::pair<std::string, Rigid3d>> named;
      for (const DatabaseImage& image : reference) {
        named.emplace_back(image.name, truth.FindImageWithName(image.name)->cam_from_world);
      }
      std::sort(named.begin(), named.end(),
                [](const auto& a, const auto& b) { return a.first < b.first; });
      for (const auto& [name, pose] : named) in_order.push_back(pose);
    }
    const double radius = radius_steps * MedianStep(in_order).distance;
    std::vector<FeatureDescriptors> descriptors;
    for (const DatabaseImage& image : reference) {
      descriptors.push_back(database.ReadDescriptors(image.image_id));
    }
    std::vector<const FeatureDescriptors*> pointers;
    for (const FeatureDescriptors& d : descriptors) pointers.push_back(&d);
    Timer timer;
    const VisualVocabulary vocabulary = VisualVocabulary::Train(pointers, options);
    const double train_s = timer.ElapsedSeconds();
    timer.Restart();
    ImageRetrieval retrieval;
    for (size_t i = 0; i < reference.size(); ++i) {
      retrieval.Add(reference[i].image_id, vocabulary.Quantize(descriptors[i]));
    }
    retrieval.Finalize();
    const double index_s = timer.ElapsedSeconds();

    // colmap's lists: "Querying for image NAME [...]" then "  image_id=..,
    // image_name=NAME, score=..".
    std::map<std::string, std::vector<std::string>> colmap;
    {
      std::ifstream file(argv[4]);
      if (!file) ThrowError(argv[4], ": cannot read");
      std::string line, query;
      while (std::getline(file, line)) {
        if (line.rfind("Querying for image ", 0) == 0) {
          query = line.substr(19, line.find(' ', 19) - 19);
        }
        const size_t at = line.find("image_name=");
        if (at != std::string::npos && !query.empty()) {
          const std::string rest = line.substr(at + 11);
          colmap[query].push_back(rest.substr(0, rest.find(',')));
        }
      }
    }
    std::map<image_t, std::string> names;
    for (const DatabaseImage& image : reference) names[image.image_id] = image.name;
    const auto relevant = [&](const Image& query, const std::string& name) {
      const Image* image = truth.FindImageWithName(name);
      if (image == nullptr) return false;
      return (ProjectionCenter(image->cam_from_world) - ProjectionCenter(query.cam_from_world))
                     .norm() <= radius &&
             Axis(image->cam_from_world).dot(Axis(query.cam_from_world)) >=
                 std::cos(30.0 * M_PI / 180.0);
    };
    // Over the frames with a relevant reference image (the others have
    // nothing to find).
    const auto score = [&](const Image& query, const std::vector<std::string>& ranked,
                           Score* total) {
      size_t num = 0;
      for (size_t k = 0; k < ranked.size() && k < num_images; ++k) {
        num += relevant(query, ranked[k]) ? 1 : 0;
      }
      total->recall += num > 0 ? 1.0 : 0.0;
      total->top1 += !ranked.empty() && relevant(query, ranked[0]) ? 1.0 : 0.0;
      total->relevant += static_cast<double>(num);
    };
    Score ours, stock;
    size_t num_queries = 0, num_answerable = 0;
    double query_s = 0.0;
    for (const std::string& name : queries) {
      const Image* query = truth.FindImageWithName(name);
      const auto it = query_images.find(name);
      if (query == nullptr || it == query_images.end()) continue;
      ++num_queries;
      bool answerable = false;
      for (const DatabaseImage& image : reference) answerable |= relevant(*query, image.name);
      num_answerable += answerable ? 1 : 0;
      if (!answerable) continue;
      timer.Restart();
      std::vector<std::string> ranked;
      for (const auto& [id, value] : retrieval.Query(
               vocabulary.Quantize(database.ReadDescriptors(it->second.image_id)), num_images)) {
        ranked.push_back(names[id]);
      }
      query_s += timer.ElapsedSeconds();
      score(*query, ranked, &ours);
      score(*query, colmap[name], &stock);
    }
    if (num_answerable == 0) ThrowError("no query frame has a relevant reference image");
    const double n = static_cast<double>(num_answerable);
    std::cout << "radius " << radius << "\nqueries " << num_queries << "\nanswerable "
              << num_answerable << "\nwords " << vocabulary.num_words() << "\ntrain_s " << train_s
              << "\nindex_s " << index_s << "\nquery_ms " << 1e3 * query_s / n << "\n";
    for (const auto& [method, total] : {std::pair{"ours", ours}, std::pair{"colmap", stock}}) {
      std::cout << method << "_recall " << total.recall / n << "\n"
                << method << "_top1 " << total.top1 / n << "\n"
                << method << "_relevant " << total.relevant / n << "\n";
    }
    return 0;
  } catch (const std::exception& error) {
    std::cerr << argv[0] << ": " << error.what() << "\n";
    return 1;
  }
}
