#include "inspection/inspection_report.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <ctime>
#include <fstream>
#include <map>
#include <sstream>
#include <unordered_map>

#include <glog/logging.h>
#include <Eigen/Dense>

#include "geometry/rigid3.h"
#include "image/png_io.h"
#include "inspection/report_data.h"
#include "inspection/report_figures.h"
#include "inspection/report_page.h"
#include "scene/reconstruction_io.h"
#include "util/error.h"
#include "util/file.h"
#include "util/option_check.h"
#include "util/string.h"

namespace anchorloc {
namespace fs = std::filesystem;

bool InspectionReportOptions::Check() const {
  CHECK_OPTION_NESTED(coverage);
  CHECK_OPTION_NESTED(marks);
  CHECK_OPTION_GE(thumbnail_width, 16);
  CHECK_OPTION_GE(num_frame_views, 1);
  CHECK_OPTION_GE(max_points, 1000);
  CHECK_OPTION(!three_js_dir.empty(), three_js_dir, "name a folder");
  return true;
}

namespace {

// The registered model's images by name (a linear search per frame would
// cost frames x images on a long video).
class ImagesByName {
 public:
  explicit ImagesByName(const Reconstruction& model) : model_(model) {
    for (const image_t id : model.ImageIds()) ids_[model.GetImage(id).name] = id;
  }
  const Image* Find(const std::string& name) const {
    const auto found = ids_.find(name);
    return found == ids_.end() ? nullptr : &model_.GetImage(found->second);
  }

 private:
  const Reconstruction& model_;
  std::unordered_map<std::string, image_t> ids_;
};

// The reference's images and points in the registered model: by name, and
// by id with the same position (the reference is held constant).
void FindReference(const Reconstruction& reference, const fs::path& reference_path,
                   const fs::path& input_path, const ImagesByName& images, ReportData* data) {
  for (const image_t id : reference.ImageIds()) {
    const std::string& name = reference.GetImage(id).name;
    const Image* image = images.Find(name);
    if (image == nullptr) {
      ThrowError(input_path.string(), " lacks the reference image ", name, " of ",
                 reference_path.string(), ": it was not registered against that reference");
    }
    data->reference_images.push_back(image->image_id);
    data->reference_set.insert(image->image_id);
  }
  for (const point3D_t id : reference.Point3DIds()) {
    if (!data->model.ExistsPoint3D(id)) continue;
    const Eigen::Vector3d& xyz = reference.GetPoint3D(id).xyz;
    if ((data->model.GetPoint3D(id).xyz - xyz).norm() <= 1e-6 * (1.0 + xyz.norm())) {
      data->reference_points.push_back(id);
    }
  }
  if (data->reference_points.size() < reference.NumPoints3D() / 2) {
    ThrowError(input_path.string(), " holds ", data->reference_points.size(), " of the ",
               reference.NumPoints3D(), " points of ", reference_path.string(),
               " unchanged: it was not registered against that reference (or it was moved)");
  }
}

// The frames in time order: INPUT/registration_log.csv, else the model's
// images outside the reference, by name.
void GatherFrames(const fs::path& input_path, const InspectionReportOptions& options,
                  const ImagesByName& images, InspectionReportSummary* summary, ReportData* data) {
  std::vector<FrameRecord> records;
  const fs::path log = input_path / "registration_log.csv";
  if (fs::exists(log)) {
    records = ReadRegistrationLog(log);
  } else {
    summary->warnings.push_back(StrCat(input_path.string(),
                                       " has no registration_log.csv: its images outside the "
                                       "reference are the frames, in name order"));
    for (const image_t id : data->model.ImageIds()) {
      if (data->reference_set.count(id) > 0) continue;
      FrameRecord record;
      record.name = data->model.GetImage(id).name;
      record.registered = true;
      records.push_back(record);
    }
    std::sort(records.begin(), records.end(),
              [](const FrameRecord& a, const FrameRecord& b) { return a.name < b.name; });
  }
  for (const FrameRecord& record : records) {
    ReportFrame frame;
    frame.record = record;
    const Image* image = images.Find(record.name);
    if (record.registered && image == nullptr) {
      summary->warnings.push_back(StrCat(log.string(), ": ", record.name,
                                         " is logged as registered but is not in the model"));
    }
    if (record.registered && image != nullptr) {
      frame.image_id = image->image_id;
      const Eigen::Matrix3d world_from_cam =
          image->cam_from_world.rotation.toRotationMatrix().transpose();
      frame.center = ProjectionCenter(image->cam_from_world);
      frame.direction = world_from_cam.col(2);
      frame.up = -world_from_cam.col(1);
      // The reference images sharing the most points with it.
      std::unordered_map<image_t, size_t> shared;
      for (const Point2D& point2D : image->points2D) {
        if (!point2D.HasPoint3D()) continue;
        for (const TrackElement& element : data->model.GetPoint3D(point2D.point3D_id).track) {
          if (data->reference_set.count(element.image_id) > 0) ++shared[element.image_id];
        }
      }
      frame.views.assign(shared.begin(), shared.end());
      std::sort(frame.views.begin(), frame.views.end(), [](const auto& a, const auto& b) {
        return a.second != b.second ? a.second > b.second : a.first < b.first;
      });
      if (frame.views.size() > static_cast<size_t>(options.num_frame_views)) {
        frame.views.resize(options.num_frame_views);
      }
      ++summary->num_registered;
    } else {
      frame.record.registered = false;
    }
    data->frames.push_back(std::move(frame));
  }
  summary->num_frames = data->frames.size();
}

// Writes a thumbnail `width` px wide (box filter) of a PNG (`extension`, the
// source's in lower case, is ".png"); other formats are copied as they are
// (the browser shows them). Returns false, with a
// warning, if the image cannot be read.
bool WriteThumbnail(const fs::path& source, const std::string& extension, int width,
                    const fs::path& target, std::vector<std::string>* warnings) {
  if (!fs::exists(source)) {
    warnings->push_back(StrCat(source.string(), ": no such image; no thumbnail"));
    return false;
  }
  if (extension != ".png") {
    fs::copy_file(source, target, fs::copy_options::overwrite_existing);
    return true;
  }
  try {
    const Bitmap image = ReadPng(source);
    const int out_width = std::min(width, image.width);
    const int out_height = std::max(1, image.height * out_width / image.width);
    Bitmap thumbnail(out_width, out_height, image.channels);
    for (int row = 0; row < out_height; ++row) {
      const int r0 = row * image.height / out_height;
      const int r1 = std::max(r0 + 1, (row + 1) * image.height / out_height);
      for (int column = 0; column < out_width; ++column) {
        const int c0 = column * image.width / out_width;
        const int c1 = std::max(c0 + 1, (column + 1) * image.width / out_width);
        for (int channel = 0; channel < image.channels; ++channel) {
          int sum = 0;
          for (int r = r0; r < r1; ++r) {
            for (int c = c0; c < c1; ++c) sum += image.At(c, r, channel);
          }
          thumbnail.At(column, row, channel) = static_cast<uint8_t>(sum / ((r1 - r0) * (c1 - c0)));
        }
      }
    }
    WritePng(thumbnail, target);
    return true;
  } catch (const Error& error) {
    warnings->push_back(StrCat(error.what(), "; no thumbnail"));
    return false;
  }
}

// Thumbnails of every frame and of every reference image the page shows:
// thumbs/<n>.<ext>, by image name.
std::map<std::string, std::string> WriteThumbnails(const ReportData& data,
                                                   const fs::path& image_path, int width,
                                                   const fs::path& folder,
                                                   std::vector<std::string>* warnings) {
  std::vector<std::string> names;
  for (const ReportFrame& frame : data.frames) {
    names.push_back(frame.record.name);
    for (const auto& [image_id, shared] : frame.views)
      names.push_back(data.model.GetImage(image_id).name);
  }
  if (data.marks) {
    for (const LocatedLabel& label : data.marks->labels) {
      for (const SpotView& view : label.views) names.push_back(view.name);
    }
  }
  std::map<std::string, std::string> thumbs;
  fs::create_directories(folder / "thumbs");
  for (const std::string& name : names) {
    if (thumbs.count(name) > 0) continue;
    const fs::path source = image_path / name;
    const std::string extension = StringToLower(source.extension().string());
    const std::string relative =
        StrCat("thumbs/", thumbs.size(), extension.empty() ? ".png" : extension);
    if (WriteThumbnail(source, extension, width, folder / relative, warnings)) {
      thumbs[name] = relative;
    }
  }
  return thumbs;
}

std::string Vec3(const Eigen::Vector3d& v, int precision = 7) {
  return StrCat("[", JsonNumber(v.x(), precision), ",", JsonNumber(v.y(), precision), ",",
                JsonNumber(v.z(), precision), "]");
}

std::string ThumbOf(const std::map<std::string, std::string>& thumbs, const std::string& name) {
  const auto it = thumbs.find(name);
  return it == thumbs.end() ? "null" : JsonString(it->second);
}

void WriteText(const fs::path& path, const std::string& text) {
  std::ofstream file(path);
  if (!file) ThrowError(path.string(), ": cannot open for writing");
  file << text;
  file.close();
  if (!file) ThrowError(path.string(), ": write failed");
}

// data.js: the report's data as one JavaScript assignment (a page opened
// from disk may load scripts, not fetch JSON).
void WriteDataScript(const ReportData& data, const InspectionReportInputs& inputs,
                     const InspectionReportOptions& options,
                     const std::map<std::string, std::string>& thumbs,
                     const InspectionReportSummary& summary, const fs::path& path) {
  std::ostringstream js;
  const std::time_t now = std::time(nullptr);
  char date[32];
  std::strftime(date, sizeof(date), "%Y-%m-%d %H:%M", std::localtime(&now));
  js << "window.ANCHORLOC_REPORT = {\n";
  js << "\"input_path\": " << JsonString(fs::absolute(inputs.input_path).string()) << ",\n";
  js << "\"reference_path\": " << JsonString(fs::absolute(inputs.reference_path).string()) << ",\n";
  js << "\"created\": " << JsonString(date) << ",\n";
  js << "\"num_frames\": " << summary.num_frames
     << ", \"num_registered\": " << summary.num_registered << ",\n";
  // Reference points, evenly thinned, with their colours.
  const size_t stride =
      (data.reference_points.size() + options.max_points - 1) / options.max_points;
  js << "\"points\": {\"xyz\": [";
  std::string rgb;
  bool first = true;
  for (size_t i = 0; i < data.reference_points.size(); i += std::max<size_t>(1, stride)) {
    const Point3D& point = data.model.GetPoint3D(data.reference_points[i]);
    js << (first ? "" : ",") << JsonNumber(point.xyz.x(), 7) << ',' << JsonNumber(point.xyz.y(), 7)
       << ',' << JsonNumber(point.xyz.z(), 7);
    rgb += StrCat(first ? "" : ",", static_cast<int>(point.color(0)), ",",
                  static_cast<int>(point.color(1)), ",", static_cast<int>(point.color(2)));
    first = false;
  }
  js << "], \"rgb\": [" << rgb << "]},\n";
  js << "\"reference_cameras\": [";
  for (size_t i = 0; i < data.reference_images.size(); ++i) {
    const Image& image = data.model.GetImage(data.reference_images[i]);
    js << (i ? "," : "") << "{\"name\": " << JsonString(image.name)
       << ", \"c\": " << Vec3(ProjectionCenter(image.cam_from_world)) << "}";
  }
  js << "],\n\"frames\": [\n";
  for (size_t i = 0; i < data.frames.size(); ++i) {
    const ReportFrame& frame = data.frames[i];
    js << (i ? ",\n" : "") << "{\"name\": " << JsonString(frame.record.name)
       << ", \"registered\": " << (frame.record.registered ? "true" : "false")
       << ", \"how\": " << JsonString(RegistrationMethodName(frame.record.method))
       << ", \"color\": " << JsonString(MethodColor(frame.record))
       << ", \"track\": " << JsonString(TrackConfidenceName(frame.record.confidence))
       << ", \"state\": " << JsonString(PlaceStateName(frame.record.state))
       << ", \"confidence\": " << JsonNumber(frame.record.place_confidence, 3)
       << ", \"inliers\": " << frame.record.num_inliers
       << ", \"matches\": " << frame.record.num_correspondences
       << ", \"error_px\": " << JsonNumber(frame.record.mean_reproj_error_px, 4)
       << ", \"thumb\": " << ThumbOf(thumbs, frame.record.name);
    if (frame.record.rival_ratio)
      js << ", \"rival_ratio\": " << JsonNumber(*frame.record.rival_ratio, 3);
    if (frame.image_id != kInvalidImageId) {
      js << ", \"c\": " << Vec3(frame.center) << ", \"d\": " << Vec3(frame.direction, 5)
         << ", \"u\": " << Vec3(frame.up, 5) << ", \"views\": [";
      for (size_t k = 0; k < frame.views.size(); ++k) {
        const std::string& name = data.model.GetImage(frame.views[k].first).name;
        js << (k ? "," : "") << "{\"name\": " << JsonString(name)
           << ", \"shared\": " << frame.views[k].second << ", \"thumb\": " << ThumbOf(thumbs, name)
           << "}";
      }
      js << "]";
    }
    js << "}";
  }
  js << "],\n\"marks\": [";
  if (data.marks) {
    for (size_t i = 0; i < data.marks->labels.size(); ++i) {
      const LocatedLabel& label = data.marks->labels[i];
      js << (i ? ",\n" : "\n") << "{\"label\": " << JsonString(label.label)
         << ", \"xyz\": " << Vec3(label.point) << ", \"sigma\": " << JsonNumber(label.sigma, 4)
         << ", \"frames\": [";
      for (size_t k = 0; k < label.marks.size(); ++k) {
        const Mark& mark = data.marks->marks[label.marks[k]].mark;
        js << (k ? "," : "") << "{\"name\": " << JsonString(mark.frame)
           << ", \"x\": " << JsonNumber(mark.pixel.x(), 6)
           << ", \"y\": " << JsonNumber(mark.pixel.y(), 6) << "}";
      }
      js << "], \"views\": [";
      for (size_t k = 0; k < label.views.size(); ++k) {
        const SpotView& view = label.views[k];
        js << (k ? "," : "") << "{\"name\": " << JsonString(view.name)
           << ", \"u\": " << JsonNumber(view.pixel.x(), 6)
           << ", \"v\": " << JsonNumber(view.pixel.y(), 6)
           << ", \"angle_deg\": " << JsonNumber(view.angle_deg, 3)
           << ", \"thumb\": " << ThumbOf(thumbs, view.name) << "}";
      }
      js << "]}";
    }
  }
  const Coverage& coverage = data.coverage;
  js << "],\n\"coverage\": {\"fraction\": " << JsonNumber(coverage.Fraction(), 4)
     << ", \"patch_size\": " << JsonNumber(coverage.patch_size, 4)
     << ", \"max_distance\": " << JsonNumber(coverage.max_distance, 4)
     << ", \"map\": " << JsonString(options.coverage.map == CoverageMap::kRing ? "ring" : "plane")
     << ", \"num_patches\": " << coverage.patches.size() << ",\n\"panels\": [";
  for (size_t k = 0; k < coverage.panels.size(); ++k) {
    const CoveragePanel& panel = coverage.panels[k];
    js << (k ? ",\n" : "\n") << "{\"name\": " << JsonString(panel.name)
       << ", \"wraps\": " << (panel.wraps ? "true" : "false")
       << ", \"u_min\": " << JsonNumber(panel.u_min, 6)
       << ", \"u_step\": " << JsonNumber(panel.u_step, 6)
       << ", \"v_min\": " << JsonNumber(panel.v_min, 6)
       << ", \"v_step\": " << JsonNumber(panel.v_step, 6) << ", \"num_u\": " << panel.num_u
       << ", \"display_first\": " << panel.display_first
       << ", \"display_u_start\": " << JsonNumber(panel.DisplayUStart(), 6)
       << ", \"display_count\": " << panel.display_count << ", \"num_v\": " << panel.num_v
       << ", \"cells\": [";
    bool first_cell = true;
    for (const CoveragePatch& patch : coverage.patches) {
      if (patch.panel != static_cast<int>(k)) continue;
      js << (first_cell ? "" : ",") << "[" << patch.u << "," << patch.v << ","
         << (patch.seen ? 1 : 0) << "," << patch.region << "]";
      first_cell = false;
    }
    js << "]}";
  }
  js << "],\n\"unseen\": [";
  for (size_t r = 0; r < coverage.unseen.size(); ++r) {
    const UnseenRegion& region = coverage.unseen[r];
    js << (r ? ",\n" : "\n") << "{\"panel\": " << region.panel
       << ", \"patches\": " << region.patches.size()
       << ", \"share\": " << JsonNumber(coverage.Share(region), 4) << ", \"u\": ["
       << JsonNumber(region.u_min, 5) << "," << JsonNumber(region.u_max, 5) << "], \"v\": ["
       << JsonNumber(region.v_min, 5) << "," << JsonNumber(region.v_max, 5)
       << "], \"centroid\": " << Vec3(region.centroid) << "}";
  }
  js << "]},\n\"warnings\": [";
  for (size_t i = 0; i < summary.warnings.size(); ++i) {
    js << (i ? "," : "") << JsonString(summary.warnings[i]);
  }
  js << "]\n};\n";
  WriteText(path, js.str());
}

void WriteCoverageTables(const Coverage& coverage, const fs::path& folder) {
  const fs::path patches_path = folder / "coverage.csv";
  std::ofstream patches = OpenCsv(patches_path,
                                  "panel,u_min,u_max,v_min,v_max,X,Y,Z,points,points_seen,seen,"
                                  "unseen_area");
  for (const CoveragePatch& patch : coverage.patches) {
    const CoveragePanel& panel = coverage.panels[patch.panel];
    patches << CsvField(panel.name) << ',' << panel.u_min + patch.u * panel.u_step << ','
            << panel.u_min + (patch.u + 1) * panel.u_step << ','
            << panel.v_min + patch.v * panel.v_step << ','
            << panel.v_min + (patch.v + 1) * panel.v_step << ',' << patch.centroid.x() << ','
            << patch.centroid.y() << ',' << patch.centroid.z() << ',' << patch.points.size() << ','
            << patch.num_seen << ',' << (patch.seen ? 1 : 0) << ',';
    if (patch.region >= 0) patches << patch.region + 1;
    patches << '\n';
  }
  CloseCsv(&patches, patches_path);
  const fs::path areas_path = folder / "unseen_areas.csv";
  std::ofstream areas =
      OpenCsv(areas_path, "area,panel,patches,share,u_min,u_max,v_min,v_max,X,Y,Z");
  for (size_t r = 0; r < coverage.unseen.size(); ++r) {
    const UnseenRegion& region = coverage.unseen[r];
    areas << r + 1 << ',' << CsvField(coverage.panels[region.panel].name) << ','
          << region.patches.size() << ',' << coverage.Share(region) << ',' << region.u_min << ','
          << region.u_max << ',' << region.v_min << ',' << region.v_max << ','
          << region.centroid.x() << ',' << region.centroid.y() << ',' << region.centroid.z()
          << '\n';
  }
  CloseCsv(&areas, areas_path);
}

}  // namespace

InspectionReportSummary WriteInspectionReport(const InspectionReportInputs& inputs,
                                              const InspectionReportOptions& options,
                                              const fs::path& folder) {
  ThrowIfInvalid(options, "InspectionReportOptions");
  const fs::path three = fs::path(options.three_js_dir) / "build" / "three.min.js";
  const fs::path orbit =
      fs::path(options.three_js_dir) / "examples" / "js" / "controls" / "OrbitControls.js";
  for (const fs::path& script : {three, orbit}) {
    RequireFile(script, "three.js (Debian's libjs-three; set --three_js_dir)");
  }
  InspectionReportSummary summary;
  ReportData data;
  data.model = ReadReconstruction(inputs.input_path);
  const Reconstruction reference = ReadReconstruction(inputs.reference_path);
  const ImagesByName images(data.model);
  FindReference(reference, inputs.reference_path, inputs.input_path, images, &data);
  GatherFrames(inputs.input_path, options, images, &summary, &data);

  std::vector<image_t> registered;
  for (const ReportFrame& frame : data.frames) {
    if (frame.image_id != kInvalidImageId) registered.push_back(frame.image_id);
  }
  data.coverage = ComputeCoverage(data.model, data.reference_points, data.reference_set, registered,
                                  options.coverage);
  summary.coverage = data.coverage.Fraction();
  summary.num_patches = data.coverage.patches.size();
  summary.num_unseen_regions = data.coverage.unseen.size();

  fs::create_directories(folder);
  // Logged as they arise; the marks' by WriteMarkOutputs.
  for (const std::string& warning : summary.warnings) LOG(WARNING) << warning;
  if (!inputs.point_list_path.empty()) {
    data.marks = PlaceMarks(data.model, ReadMarkList(inputs.point_list_path), data.reference_set,
                            options.marks);
    WriteMarkOutputs(data.model, *data.marks, inputs.point_list_path.string(), folder / "marks");
    summary.num_mark_lines = data.marks->list.marks.size() + data.marks->list.errors.size();
    summary.num_marks_placed = data.marks->NumLocated();
    summary.num_labels = data.marks->labels.size();
    for (const std::string& error : data.marks->list.errors) summary.warnings.push_back(error);
    for (const LocatedMark& mark : data.marks->marks) {
      if (!mark.located) {
        summary.warnings.push_back(
            StrCat(inputs.point_list_path.string(), ":", mark.mark.line, ": ", mark.error));
      }
    }
  }
  std::map<std::string, std::string> thumbs;
  if (!inputs.image_path.empty()) {
    RequireDirectory(inputs.image_path, "image folder (--image_path)");
    std::vector<std::string> thumbnail_warnings;
    thumbs = WriteThumbnails(data, inputs.image_path, options.thumbnail_width, folder,
                             &thumbnail_warnings);
    for (const std::string& warning : thumbnail_warnings) LOG(WARNING) << warning;
    summary.warnings.insert(summary.warnings.end(), thumbnail_warnings.begin(),
                            thumbnail_warnings.end());
  }
  summary.num_thumbnails = thumbs.size();

  fs::create_directories(folder / "js");
  fs::copy_file(three, folder / "js" / "three.min.js", fs::copy_options::overwrite_existing);
  fs::copy_file(orbit, folder / "js" / "OrbitControls.js", fs::copy_options::overwrite_existing);
  WriteText(folder / "index.html", kReportIndexHtml);
  WriteText(folder / "report.js", kReportScript);
  WriteDataScript(data, inputs, options, thumbs, summary, folder / "data.js");
  WriteCoverageTables(data.coverage, folder);
  WriteOverviewFigure(data, folder / "overview.png");
  WriteTimelineFigure(data, folder / "timeline.png");
  WriteCoverageFigure(data, folder / "coverage.png");
  return summary;
}

}  // namespace anchorloc
