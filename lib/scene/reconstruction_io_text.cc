// COLMAP 3.8 text model files. Records are space-separated lines; lines that
// are empty or start with '#' are skipped, except that in images.txt the line
// after an image line always holds its points2D (and may be empty).
#include <charconv>
#include <cmath>
#include <fstream>
#include <limits>
#include <locale>
#include <sstream>

#include "scene/reconstruction_io.h"
#include "util/error.h"
#include "util/file.h"
#include "util/string.h"

namespace anchorloc {
namespace fs = std::filesystem;
namespace {

// Error context for one line of a text file.
class LineContext {
 public:
  LineContext(const fs::path& path, size_t line_index)
      : path_(path.string()), line_number_(line_index + 1) {}
  void SetRecord(std::string record) { record_ = std::move(record); }

  [[noreturn]] void Fail(const std::string& problem) const {
    if (record_.empty()) ThrowError(path_, ":", line_number_, ": ", problem);
    ThrowError(path_, ":", line_number_, ": ", record_, ": ", problem);
  }

  template <typename T>
  T ParseInteger(const std::string& token, const char* field) const {
    T value{};
    const char* end = token.data() + token.size();
    const auto [ptr, ec] = std::from_chars(token.data(), end, value);
    if (ec == std::errc::result_out_of_range) {
      Fail(StrCat(field, " '", token, "' is out of range"));
    }
    if (ec != std::errc() || ptr != end) {
      Fail(StrCat(field, " '", token, "' is not an integer"));
    }
    return value;
  }

  double ParseDouble(const std::string& token, const char* field) const {
    double value = 0.0;
    const char* end = token.data() + token.size();
    const auto [ptr, ec] = std::from_chars(token.data(), end, value);
    if (ec != std::errc() || ptr != end) {
      Fail(StrCat(field, " '", token, "' is not a number"));
    }
    return value;
  }

  double ParseFiniteDouble(const std::string& token, const char* field) const {
    const double value = ParseDouble(token, field);
    if (!std::isfinite(value)) Fail(StrCat(field, " '", token, "' is not finite"));
    return value;
  }

 private:
  std::string path_;
  size_t line_number_;
  std::string record_;
};

bool IsSkipped(const std::string& trimmed_line) {
  return trimmed_line.empty() || trimmed_line[0] == '#';
}

void ReadCameras(const fs::path& path, Reconstruction* reconstruction) {
  const std::vector<std::string> lines = ReadLines(path);
  for (size_t i = 0; i < lines.size(); ++i) {
    if (IsSkipped(StringTrim(lines[i]))) continue;
    LineContext context(path, i);
    const std::vector<std::string> fields = SplitWhitespace(lines[i]);
    if (fields.size() < 5) {
      context.Fail(
          StrCat("expected CAMERA_ID MODEL WIDTH HEIGHT PARAMS[], got ", fields.size(), " fields"));
    }
    Camera camera;
    camera.camera_id = context.ParseInteger<camera_t>(fields[0], "CAMERA_ID");
    context.SetRecord(StrCat("camera ", camera.camera_id));
    if (reconstruction->ExistsCamera(camera.camera_id)) context.Fail("duplicate camera id");
    try {
      camera.model_id = CameraModelFromName(fields[1]);
    } catch (const Error& error) {
      context.Fail(error.what());
    }
    camera.width = context.ParseInteger<uint64_t>(fields[2], "WIDTH");
    camera.height = context.ParseInteger<uint64_t>(fields[3], "HEIGHT");
    for (size_t k = 4; k < fields.size(); ++k) {
      camera.params.push_back(context.ParseDouble(fields[k], "PARAMS"));
    }
    const std::string problem = internal::CameraProblem(camera);
    if (!problem.empty()) context.Fail(problem);
    reconstruction->AddCamera(std::move(camera));
  }
}

// Splits an image line into its 9 leading fields and the name (the rest of
// the line, so names may hold spaces).
bool SplitImageLine(const std::string& line, std::vector<std::string>* fields, std::string* name) {
  fields->clear();
  size_t i = 0;
  const auto is_space = [](char c) { return std::isspace(static_cast<unsigned char>(c)); };
  while (fields->size() < 9) {
    while (i < line.size() && is_space(line[i])) ++i;
    const size_t begin = i;
    while (i < line.size() && !is_space(line[i])) ++i;
    if (i == begin) return false;
    fields->push_back(line.substr(begin, i - begin));
  }
  *name = StringTrim(std::string_view(line).substr(i));
  return !name->empty();
}

void ReadImages(const fs::path& path, const fs::path& cameras_path,
                Reconstruction* reconstruction) {
  const std::vector<std::string> lines = ReadLines(path);
  std::vector<std::string> fields;
  for (size_t i = 0; i < lines.size(); ++i) {
    if (IsSkipped(StringTrim(lines[i]))) continue;
    LineContext context(path, i);
    Image image;
    if (!SplitImageLine(lines[i], &fields, &image.name)) {
      context.Fail("expected IMAGE_ID QW QX QY QZ TX TY TZ CAMERA_ID NAME");
    }
    image.image_id = context.ParseInteger<image_t>(fields[0], "IMAGE_ID");
    context.SetRecord(StrCat("image ", image.image_id));
    if (reconstruction->ExistsImage(image.image_id)) context.Fail("duplicate image id");
    image.cam_from_world.rotation = Eigen::Quaterniond(
        context.ParseDouble(fields[1], "QW"), context.ParseDouble(fields[2], "QX"),
        context.ParseDouble(fields[3], "QY"), context.ParseDouble(fields[4], "QZ"));
    const std::string problem = internal::QuaternionProblem(image.cam_from_world.rotation);
    if (!problem.empty()) context.Fail(problem);
    image.cam_from_world.translation = Eigen::Vector3d(context.ParseFiniteDouble(fields[5], "TX"),
                                                       context.ParseFiniteDouble(fields[6], "TY"),
                                                       context.ParseFiniteDouble(fields[7], "TZ"));
    image.camera_id = context.ParseInteger<camera_t>(fields[8], "CAMERA_ID");
    if (!reconstruction->ExistsCamera(image.camera_id)) {
      context.Fail(StrCat("refers to camera ", image.camera_id, ", which ", cameras_path.string(),
                          " lacks"));
    }

    ++i;
    if (i == lines.size()) context.Fail("the file ends before the image's points2D line");
    LineContext points_context(path, i);
    points_context.SetRecord(StrCat("image ", image.image_id, " points2D"));
    if (StringStartsWith(StringTrim(lines[i]), "#")) {
      points_context.Fail("expected the points2D line, found a comment");
    }
    const std::vector<std::string> point_fields = SplitWhitespace(lines[i]);
    if (point_fields.size() % 3 != 0) {
      points_context.Fail(
          StrCat("expected triples X Y POINT3D_ID, got ", point_fields.size(), " fields"));
    }
    image.points2D.resize(point_fields.size() / 3);
    for (size_t k = 0; k < image.points2D.size(); ++k) {
      Point2D& point2D = image.points2D[k];
      point2D.xy = Eigen::Vector2d(points_context.ParseDouble(point_fields[3 * k], "X"),
                                   points_context.ParseDouble(point_fields[3 * k + 1], "Y"));
      const std::string& id = point_fields[3 * k + 2];
      point2D.point3D_id =
          id == "-1" ? kInvalidPoint3DId : points_context.ParseInteger<point3D_t>(id, "POINT3D_ID");
    }
    reconstruction->AddImage(std::move(image));
  }
}

void ReadPoints3D(const fs::path& path, Reconstruction* reconstruction) {
  const std::vector<std::string> lines = ReadLines(path);
  for (size_t i = 0; i < lines.size(); ++i) {
    if (IsSkipped(StringTrim(lines[i]))) continue;
    LineContext context(path, i);
    const std::vector<std::string> fields = SplitWhitespace(lines[i]);
    if (fields.size() < 8 || fields.size() % 2 != 0) {
      context.Fail(
          StrCat("expected POINT3D_ID X Y Z R G B ERROR and pairs IMAGE_ID "
                 "POINT2D_IDX, got ",
                 fields.size(), " fields"));
    }
    const point3D_t point3D_id = context.ParseInteger<point3D_t>(fields[0], "POINT3D_ID");
    context.SetRecord(StrCat("point3D ", point3D_id));
    if (point3D_id == kInvalidPoint3DId) context.Fail("the id is the invalid id");
    if (reconstruction->ExistsPoint3D(point3D_id)) context.Fail("duplicate point3D id");
    Point3D point3D;
    point3D.xyz = Eigen::Vector3d(context.ParseFiniteDouble(fields[1], "X"),
                                  context.ParseFiniteDouble(fields[2], "Y"),
                                  context.ParseFiniteDouble(fields[3], "Z"));
    for (int k = 0; k < 3; ++k) {
      const int value = context.ParseInteger<int>(fields[4 + k], "color");
      if (value < 0 || value > 255) {
        context.Fail(StrCat("color ", value, " is outside 0..255"));
      }
      point3D.color[k] = static_cast<uint8_t>(value);
    }
    point3D.error = context.ParseDouble(fields[7], "ERROR");
    point3D.track.resize((fields.size() - 8) / 2);
    for (size_t k = 0; k < point3D.track.size(); ++k) {
      point3D.track[k].image_id = context.ParseInteger<image_t>(fields[8 + 2 * k], "IMAGE_ID");
      point3D.track[k].point2D_idx =
          context.ParseInteger<point2D_t>(fields[9 + 2 * k], "POINT2D_IDX");
    }
    reconstruction->AddPoint3DWithId(point3D_id, std::move(point3D));
  }
}

// A stream formatting numbers as COLMAP's text writer does: "C" locale,
// 17 significant digits.
std::ostringstream MakeStream() {
  std::ostringstream stream;
  stream.imbue(std::locale::classic());
  stream.precision(17);
  return stream;
}

// Drops the last character (COLMAP's writers append a space to every field
// and then cut one; an empty string stays empty).
std::string DropLast(const std::string& text) {
  return text.empty() ? text : text.substr(0, text.size() - 1);
}

void WriteFile(const fs::path& path, const std::string& contents) {
  std::ofstream file(path, std::ios::trunc);
  if (!file) ThrowError(path.string(), ": cannot open for writing");
  file << contents;
  file.close();
  if (!file) ThrowError(path.string(), ": write error");
}

}  // namespace

Reconstruction ReadReconstructionText(const fs::path& folder) {
  RequireDirectory(folder, "model folder");
  const Reconstruction::SourceNames sources{(folder / "cameras.txt").string(),
                                            (folder / "images.txt").string(),
                                            (folder / "points3D.txt").string()};
  Reconstruction reconstruction;
  ReadCameras(sources.cameras, &reconstruction);
  ReadImages(sources.images, sources.cameras, &reconstruction);
  ReadPoints3D(sources.points3D, &reconstruction);
  reconstruction.CheckConsistency(sources);
  return reconstruction;
}

void WriteReconstructionText(const Reconstruction& reconstruction, const fs::path& folder) {
  RequireDirectory(folder, "output folder");
  const size_t num_observations = internal::NumObservationsOfImages(reconstruction);

  std::ostringstream cameras = MakeStream();
  cameras << "# Camera list with one line of data per camera:\n"
          << "#   CAMERA_ID, MODEL, WIDTH, HEIGHT, PARAMS[]\n"
          << "# Number of cameras: " << reconstruction.NumCameras() << "\n";
  for (const camera_t camera_id : reconstruction.CameraIds()) {
    const Camera& camera = reconstruction.GetCamera(camera_id);
    std::ostringstream line = MakeStream();
    line << camera_id << " " << CameraModelName(camera.model_id) << " " << camera.width << " "
         << camera.height << " ";
    for (const double param : camera.params) line << param << " ";
    cameras << DropLast(line.str()) << "\n";
  }
  WriteFile(folder / "cameras.txt", cameras.str());

  std::ostringstream images = MakeStream();
  const double mean_observations =
      reconstruction.NumImages() == 0
          ? 0.0
          : num_observations / static_cast<double>(reconstruction.NumImages());
  images << "# Image list with two lines of data per image:\n"
         << "#   IMAGE_ID, QW, QX, QY, QZ, TX, TY, TZ, CAMERA_ID, NAME\n"
         << "#   POINTS2D[] as (X, Y, POINT3D_ID)\n"
         << "# Number of images: " << reconstruction.NumImages()
         << ", mean observations per image: " << mean_observations << "\n";
  for (const image_t image_id : reconstruction.ImageIds()) {
    const Image& image = reconstruction.GetImage(image_id);
    const Eigen::Vector4d qvec = internal::QvecForWriting(image.cam_from_world.rotation);
    const Eigen::Vector3d& t = image.cam_from_world.translation;
    images << image_id << " " << qvec[0] << " " << qvec[1] << " " << qvec[2] << " " << qvec[3]
           << " " << t[0] << " " << t[1] << " " << t[2] << " " << image.camera_id << " "
           << image.name << "\n";
    std::ostringstream line = MakeStream();
    for (const Point2D& point2D : image.points2D) {
      line << point2D.xy.x() << " " << point2D.xy.y() << " ";
      if (point2D.HasPoint3D()) {
        line << point2D.point3D_id << " ";
      } else {
        line << -1 << " ";
      }
    }
    images << DropLast(line.str()) << "\n";
  }
  WriteFile(folder / "images.txt", images.str());

  std::ostringstream points = MakeStream();
  const double mean_track_length =
      reconstruction.NumPoints3D() == 0
          ? 0.0
          : num_observations / static_cast<double>(reconstruction.NumPoints3D());
  points << "# 3D point list with one line of data per point:\n"
         << "#   POINT3D_ID, X, Y, Z, R, G, B, ERROR, TRACK[] as (IMAGE_ID, POINT2D_IDX)\n"
         << "# Number of points: " << reconstruction.NumPoints3D()
         << ", mean track length: " << mean_track_length << "\n";
  for (const point3D_t point3D_id : reconstruction.Point3DIds()) {
    const Point3D& point3D = reconstruction.GetPoint3D(point3D_id);
    // The fixed fields keep their trailing space even when the track is empty.
    points << point3D_id << " " << point3D.xyz[0] << " " << point3D.xyz[1] << " " << point3D.xyz[2]
           << " " << static_cast<int>(point3D.color[0]) << " " << static_cast<int>(point3D.color[1])
           << " " << static_cast<int>(point3D.color[2]) << " " << point3D.error << " ";
    std::ostringstream line = MakeStream();
    for (const TrackElement& element : point3D.track) {
      line << element.image_id << " " << element.point2D_idx << " ";
    }
    points << DropLast(line.str()) << "\n";
  }
  WriteFile(folder / "points3D.txt", points.str());
}

}  // namespace anchorloc
