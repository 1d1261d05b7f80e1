#include "inspection/mark_outputs.h"

#include <fstream>

#include <glog/logging.h>

#include "scene/reconstruction_io.h"
#include "util/error.h"
#include "util/file.h"
#include "util/string.h"

namespace anchorloc {
namespace fs = std::filesystem;

size_t PlacedMarks::NumLocated() const {
  size_t num_located = 0;
  for (const LocatedMark& mark : marks) num_located += mark.located ? 1 : 0;
  return num_located;
}

PlacedMarks PlaceMarks(const Reconstruction& model, MarkList list,
                       const std::unordered_set<image_t>& reference_images,
                       const MarkLocationOptions& options) {
  PlacedMarks placed;
  placed.list = std::move(list);
  for (const Mark& mark : placed.list.marks) {
    placed.marks.push_back(LocateMark(model, mark, options));
  }
  placed.labels = CombineLabels(model, placed.marks, reference_images, options);
  // A mark far from its label's triangulation is skipped too.
  for (const LocatedLabel& label : placed.labels) {
    for (const size_t i : label.inconsistent) {
      LocatedMark& mark = placed.marks[i];
      mark.located = false;
      mark.error = StrCat("its surface point lies ", (mark.point - label.point).norm(),
                          " from where the ", label.marks.size() + label.inconsistent.size(),
                          " marks of ", label.label, " meet; left out");
    }
  }
  return placed;
}

namespace {

// FOLDER/marks/: the marked frames and the views as images (no points2D), one
// red point a label (no track), readable by colmap.
void WriteMarksModel(const Reconstruction& model, const PlacedMarks& placed,
                     const fs::path& folder) {
  Reconstruction out;
  const auto add_image = [&](image_t image_id) {
    if (out.ExistsImage(image_id)) return;
    Image image = model.GetImage(image_id);
    image.points2D.clear();
    if (!out.ExistsCamera(image.camera_id)) out.AddCamera(model.GetCamera(image.camera_id));
    out.AddImage(image);
  };
  for (const LocatedLabel& label : placed.labels) {
    for (const size_t i : label.marks) {
      add_image(model.FindImageWithName(placed.marks[i].mark.frame)->image_id);
    }
    for (const SpotView& view : label.views) add_image(view.image_id);
  }
  point3D_t id = 1;
  for (const LocatedLabel& label : placed.labels) {
    Point3D point;
    point.xyz = label.point;
    point.color = Eigen::Matrix<uint8_t, 3, 1>(255, 0, 0);
    point.error = 0.0;
    out.AddPoint3DWithId(id++, point);
  }
  fs::create_directories(folder);
  WriteReconstructionText(out, folder);
}

}  // namespace

void WriteMarkOutputs(const Reconstruction& model, const PlacedMarks& placed,
                      const std::string& list_path, const fs::path& folder) {
  fs::create_directories(folder);
  const fs::path points_path = folder / "points.csv";
  std::ofstream points = OpenCsv(points_path, "label,frame,x,y,X,Y,Z,sigma_mm,surface_points");
  for (const LocatedMark& mark : placed.marks) {
    if (!mark.located) continue;
    points << mark.mark.label << ',' << mark.mark.frame << ',' << mark.mark.pixel.x() << ','
           << mark.mark.pixel.y() << ',' << mark.point.x() << ',' << mark.point.y() << ','
           << mark.point.z() << ',' << mark.sigma << ',' << mark.num_surface_points << '\n';
  }
  // A label's spot from all its marks: frame "*", no pixel.
  for (const LocatedLabel& label : placed.labels) {
    size_t num_surface = 0;
    for (const size_t i : label.marks) num_surface += placed.marks[i].num_surface_points;
    points << label.label << ",*,,," << label.point.x() << ',' << label.point.y() << ','
           << label.point.z() << ',' << label.sigma << ',' << num_surface << '\n';
  }
  CloseCsv(&points, points_path);

  const fs::path views_path = folder / "views.csv";
  std::ofstream views =
      OpenCsv(views_path, "label,reference_image,u,v,angle_deg,distance,visibility,rank");
  for (const LocatedLabel& label : placed.labels) {
    for (size_t rank = 0; rank < label.views.size(); ++rank) {
      const SpotView& view = label.views[rank];
      views << label.label << ',' << view.name << ',' << view.pixel.x() << ',' << view.pixel.y()
            << ',' << view.angle_deg << ',' << view.distance << ',' << view.visibility << ','
            << rank + 1 << '\n';
    }
  }
  CloseCsv(&views, views_path);

  const fs::path skipped_path = folder / "skipped.csv";
  std::ofstream skipped = OpenCsv(skipped_path, "line,frame,label,reason");
  for (const std::string& error : placed.list.errors) {
    LOG(WARNING) << error;
    skipped << ",,,\"" << error << "\"\n";
  }
  for (const LocatedMark& mark : placed.marks) {
    if (mark.located) continue;
    LOG(WARNING) << list_path << ":" << mark.mark.line << ": " << mark.error;
    skipped << mark.mark.line << ',' << mark.mark.frame << ',' << mark.mark.label << ",\""
            << mark.error << "\"\n";
  }
  CloseCsv(&skipped, skipped_path);
  WriteMarksModel(model, placed, folder / "marks");
}

}  // namespace anchorloc
