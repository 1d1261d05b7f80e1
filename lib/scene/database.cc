#include "scene/database.h"

#include <sqlite3.h>

#include <cctype>
#include <cmath>
#include <cstring>
#include <exception>
#include <map>
#include <set>
#include <unordered_map>

#include <Eigen/Geometry>
#include <Eigen/LU>

#include "scene/camera_models.h"
#include "scene/database_sqlite.h"
#include "util/error.h"

namespace anchorloc {
namespace {

namespace fs = std::filesystem;
using internal::PairName;
using internal::ReadFixedBlob;
using internal::ReadMatchesBlob;
using internal::ReadMatrixBlob;
using internal::Statement;
using internal::SwapMatchColumns;

// COLMAP 3.8 writes this into PRAGMA user_version.
constexpr int kColmapVersionNumber = 3800;

// The COLMAP 3.8 schema (same tables, columns and constraints as
// `colmap database_creator` writes), so stock colmap accepts our files.
const char* const kCreateSchemaSql =
    "CREATE TABLE IF NOT EXISTS cameras"
    " (camera_id INTEGER PRIMARY KEY AUTOINCREMENT NOT NULL,"
    "  model INTEGER NOT NULL,"
    "  width INTEGER NOT NULL,"
    "  height INTEGER NOT NULL,"
    "  params BLOB,"
    "  prior_focal_length INTEGER NOT NULL);"
    "CREATE TABLE IF NOT EXISTS images"
    " (image_id INTEGER PRIMARY KEY AUTOINCREMENT NOT NULL,"
    "  name TEXT NOT NULL UNIQUE,"
    "  camera_id INTEGER NOT NULL,"
    "  prior_qw REAL, prior_qx REAL, prior_qy REAL, prior_qz REAL,"
    "  prior_tx REAL, prior_ty REAL, prior_tz REAL,"
    "  CONSTRAINT image_id_check CHECK(image_id >= 0 and image_id < 2147483647),"
    "  FOREIGN KEY(camera_id) REFERENCES cameras(camera_id));"
    "CREATE UNIQUE INDEX IF NOT EXISTS index_name ON images(name);"
    "CREATE TABLE IF NOT EXISTS keypoints"
    " (image_id INTEGER PRIMARY KEY NOT NULL,"
    "  rows INTEGER NOT NULL,"
    "  cols INTEGER NOT NULL,"
    "  data BLOB,"
    "  FOREIGN KEY(image_id) REFERENCES images(image_id) ON DELETE CASCADE);"
    "CREATE TABLE IF NOT EXISTS descriptors"
    " (image_id INTEGER PRIMARY KEY NOT NULL,"
    "  rows INTEGER NOT NULL,"
    "  cols INTEGER NOT NULL,"
    "  data BLOB,"
    "  FOREIGN KEY(image_id) REFERENCES images(image_id) ON DELETE CASCADE);"
    "CREATE TABLE IF NOT EXISTS matches"
    " (pair_id INTEGER PRIMARY KEY NOT NULL,"
    "  rows INTEGER NOT NULL,"
    "  cols INTEGER NOT NULL,"
    "  data BLOB);"
    "CREATE TABLE IF NOT EXISTS two_view_geometries"
    " (pair_id INTEGER PRIMARY KEY NOT NULL,"
    "  rows INTEGER NOT NULL,"
    "  cols INTEGER NOT NULL,"
    "  data BLOB,"
    "  config INTEGER NOT NULL,"
    "  F BLOB, E BLOB, H BLOB, qvec BLOB, tvec BLOB);";

// Columns we read from each table. The image prior columns are optional since
// COLMAP >= 3.10 moved pose priors into their own table.
const std::map<std::string, std::vector<std::string>>& RequiredColumns() {
  static const std::map<std::string, std::vector<std::string>> kColumns = {
      {"cameras", {"camera_id", "model", "width", "height", "params", "prior_focal_length"}},
      {"images", {"image_id", "name", "camera_id"}},
      {"keypoints", {"image_id", "rows", "cols", "data"}},
      {"descriptors", {"image_id", "rows", "cols", "data"}},
      {"matches", {"pair_id", "rows", "cols", "data"}},
      {"two_view_geometries",
       {"pair_id", "rows", "cols", "data", "config", "F", "E", "H", "qvec", "tvec"}},
  };
  return kColumns;
}
const char* const kPriorColumns[] = {"prior_qw", "prior_qx", "prior_qy", "prior_qz",
                                     "prior_tx", "prior_ty", "prior_tz"};

// SQLite URIs need '%', '?' and '#' escaped; escaping everything except
// unreserved characters and '/' is always safe.
std::string FileUri(const fs::path& path) {
  static const char kHex[] = "0123456789ABCDEF";
  std::string uri = "file:";
  for (const unsigned char c : fs::absolute(path).string()) {
    if (std::isalnum(c) || c == '/' || c == '-' || c == '_' || c == '.' || c == '~') {
      uri += static_cast<char>(c);
    } else {
      uri += '%';
      uri += kHex[c >> 4];
      uri += kHex[c & 15];
    }
  }
  return uri;
}

Eigen::Quaterniond QuaternionFromWxyz(const Eigen::Vector4d& wxyz) {
  return Eigen::Quaterniond(wxyz(0), wxyz(1), wxyz(2), wxyz(3));
}

}  // namespace

std::optional<Rigid3d> DatabaseImage::PriorCamFromWorld() const {
  if (!prior_qvec || !prior_tvec) return std::nullopt;
  return Rigid3d(QuaternionFromWxyz(*prior_qvec).normalized(), *prior_tvec);
}

TwoViewGeometry InvertTwoViewGeometry(const TwoViewGeometry& geometry) {
  TwoViewGeometry inverted = geometry;
  SwapMatchColumns(&inverted.inlier_matches);
  if (geometry.F) inverted.F = geometry.F->transpose();
  if (geometry.E) inverted.E = geometry.E->transpose();
  // COLMAP leaves H zero when it was not estimated; a singular H stays as is.
  if (geometry.H && geometry.H->determinant() != 0.0) inverted.H = geometry.H->inverse();
  // A zero qvec means "no relative pose computed" (COLMAP's default).
  if (geometry.qvec && geometry.tvec && geometry.qvec->norm() > 0.0) {
    const Eigen::Quaterniond cam2_from_cam1 = QuaternionFromWxyz(*geometry.qvec).normalized();
    const Eigen::Quaterniond cam1_from_cam2 = cam2_from_cam1.conjugate();
    inverted.qvec = Eigen::Vector4d(cam1_from_cam2.w(), cam1_from_cam2.x(), cam1_from_cam2.y(),
                                    cam1_from_cam2.z());
    inverted.tvec = -(cam1_from_cam2 * *geometry.tvec);
  }
  return inverted;
}

Database Database::Open(const fs::path& path, Mode mode) { return Database(path, mode); }

Database::Database(const fs::path& path, Mode mode) : impl_(std::make_unique<Impl>()) {
  impl_->path = path;
  impl_->mode = mode;
  const std::string file = path.string();
  std::error_code ec;
  int rc = SQLITE_OK;
  if (mode == Mode::kReadOnly) {
    if (!fs::is_regular_file(path, ec)) ThrowError(file, ": cannot open database: no such file");
    // A cleanly closed database (no -wal or -journal file) is opened
    // immutable: then SQLite creates no -shm/-wal files either and works on
    // read-only media. A side file means another connection is live or
    // crashed: then read through it with normal locking.
    const bool live = fs::exists(file + "-wal", ec) || fs::exists(file + "-journal", ec);
    const std::string uri = FileUri(path) + (live ? "?mode=ro" : "?mode=ro&immutable=1");
    rc = sqlite3_open_v2(uri.c_str(), &impl_->db, SQLITE_OPEN_READONLY | SQLITE_OPEN_URI, nullptr);
  } else {
    rc = sqlite3_open_v2(file.c_str(), &impl_->db, SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE,
                         nullptr);
  }
  if (rc != SQLITE_OK) impl_->ThrowSqlite("cannot open database");

  // SQLite reads the header lazily: this first query detects non-SQLite files.
  std::set<std::string> tables;
  {
    Statement stmt(*impl_, "SELECT name FROM sqlite_master WHERE type='table';",
                   "not an SQLite database");
    while (stmt.Step()) {
      tables.insert(reinterpret_cast<const char*>(sqlite3_column_text(stmt.get(), 0)));
    }
  }

  if (mode == Mode::kReadWrite) {
    impl_->Exec("PRAGMA foreign_keys=ON;", "cannot configure database");
    impl_->Exec("PRAGMA journal_mode=WAL;", "cannot configure database");
    impl_->Exec("PRAGMA synchronous=NORMAL;", "cannot configure database");
    bool missing = false;
    for (const auto& [table, columns] : RequiredColumns()) missing |= tables.count(table) == 0;
    if (missing) {
      impl_->Exec("BEGIN;", "cannot create schema");
      impl_->Exec(kCreateSchemaSql, "cannot create COLMAP schema");
      if (tables.empty()) {
        impl_->Exec(StrCat("PRAGMA user_version=", kColmapVersionNumber, ";").c_str(),
                    "cannot set schema version");
      }
      impl_->Exec("COMMIT;", "cannot create schema");
      for (const auto& [table, columns] : RequiredColumns()) tables.insert(table);
    }
  }

  for (const auto& [table, columns] : RequiredColumns()) {
    if (tables.count(table) == 0) {
      ThrowError(file, ": not a COLMAP database: table '", table, "' is missing");
    }
    std::set<std::string> present;
    Statement stmt(*impl_, StrCat("PRAGMA table_info(", table, ");"),
                   StrCat("cannot read columns of table '", table, "'"));
    while (stmt.Step()) {
      present.insert(reinterpret_cast<const char*>(sqlite3_column_text(stmt.get(), 1)));
    }
    for (const std::string& column : columns) {
      if (present.count(column) == 0) {
        ThrowError(file, ": not a COLMAP database: table '", table, "' lacks column '", column,
                   "'");
      }
    }
    if (table == "images") {
      impl_->has_prior_columns = true;
      for (const char* column : kPriorColumns) impl_->has_prior_columns &= present.count(column);
    }
  }
}

Database::~Database() = default;
Database::Database(Database&& other) noexcept = default;
Database& Database::operator=(Database&& other) noexcept = default;

const fs::path& Database::path() const { return impl_->path; }
bool Database::IsReadOnly() const { return impl_->mode == Mode::kReadOnly; }

namespace {

bool ExistsRow(Database::Impl& impl, const char* sql, int64_t id, const std::string& context) {
  Statement stmt(impl, sql, context);
  stmt.BindInt64(1, id);
  return stmt.Step();
}

size_t CountRows(Database::Impl& impl, const std::string& table) {
  Statement stmt(impl, StrCat("SELECT COUNT(*) FROM ", table, ";"),
                 StrCat("cannot count rows of ", table));
  stmt.Step();
  return static_cast<size_t>(stmt.Int64(0));
}

size_t StoredRows(Database::Impl& impl, const char* sql, int64_t id, const std::string& context) {
  Statement stmt(impl, sql, context);
  stmt.BindInt64(1, id);
  return stmt.Step() ? static_cast<size_t>(stmt.Int64(0)) : 0;
}

}  // namespace

bool Database::ExistsCamera(camera_t camera_id) const {
  return ExistsRow(*impl_, "SELECT 1 FROM cameras WHERE camera_id=?;", camera_id, "cameras");
}
bool Database::ExistsImage(image_t image_id) const {
  return ExistsRow(*impl_, "SELECT 1 FROM images WHERE image_id=?;", image_id, "images");
}
bool Database::ExistsKeypoints(image_t image_id) const {
  return ExistsRow(*impl_, "SELECT 1 FROM keypoints WHERE image_id=?;", image_id, "keypoints");
}
bool Database::ExistsDescriptors(image_t image_id) const {
  return ExistsRow(*impl_, "SELECT 1 FROM descriptors WHERE image_id=?;", image_id, "descriptors");
}
bool Database::ExistsMatches(image_t image_id1, image_t image_id2) const {
  return ExistsRow(*impl_, "SELECT 1 FROM matches WHERE pair_id=?;",
                   ImagePairToPairId(image_id1, image_id2), "matches");
}
bool Database::ExistsTwoViewGeometry(image_t image_id1, image_t image_id2) const {
  return ExistsRow(*impl_, "SELECT 1 FROM two_view_geometries WHERE pair_id=?;",
                   ImagePairToPairId(image_id1, image_id2), "two_view_geometries");
}

size_t Database::NumCameras() const { return CountRows(*impl_, "cameras"); }
size_t Database::NumImages() const { return CountRows(*impl_, "images"); }
size_t Database::NumMatchedImagePairs() const { return CountRows(*impl_, "matches"); }
size_t Database::NumVerifiedImagePairs() const { return CountRows(*impl_, "two_view_geometries"); }

size_t Database::NumKeypoints(image_t image_id) const {
  return StoredRows(*impl_, "SELECT rows FROM keypoints WHERE image_id=?;", image_id,
                    StrCat("keypoints of image ", image_id));
}
size_t Database::NumDescriptors(image_t image_id) const {
  return StoredRows(*impl_, "SELECT rows FROM descriptors WHERE image_id=?;", image_id,
                    StrCat("descriptors of image ", image_id));
}
size_t Database::NumMatches(image_t image_id1, image_t image_id2) const {
  return StoredRows(*impl_, "SELECT rows FROM matches WHERE pair_id=?;",
                    ImagePairToPairId(image_id1, image_id2),
                    StrCat("matches of ", PairName(image_id1, image_id2)));
}
size_t Database::NumInlierMatches(image_t image_id1, image_t image_id2) const {
  return StoredRows(*impl_, "SELECT rows FROM two_view_geometries WHERE pair_id=?;",
                    ImagePairToPairId(image_id1, image_id2),
                    StrCat("two_view_geometries of ", PairName(image_id1, image_id2)));
}

namespace {

Camera ReadCameraRow(const Statement& stmt) {
  Camera camera;
  camera.camera_id = static_cast<camera_t>(stmt.Int64(0));
  const std::string record = StrCat("camera ", camera.camera_id);
  try {
    camera.model_id = CameraModelFromId(static_cast<int>(stmt.Int64(1)));
  } catch (const Error& error) {
    stmt.Fail(StrCat(record, ": ", error.what()));
  }
  if (stmt.Int64(2) < 0 || stmt.Int64(3) < 0) {
    stmt.Fail(StrCat(record, ": negative size ", stmt.Int64(2), "x", stmt.Int64(3)));
  }
  camera.width = static_cast<uint64_t>(stmt.Int64(2));
  camera.height = static_cast<uint64_t>(stmt.Int64(3));
  const size_t num_bytes = stmt.NumBytes(4);
  const size_t expected = CameraModelNumParams(camera.model_id) * sizeof(double);
  if (num_bytes != expected) {
    stmt.Fail(StrCat(record, ": params blob has ", num_bytes, " bytes, ",
                     CameraModelName(camera.model_id), " needs ", expected));
  }
  camera.params.resize(num_bytes / sizeof(double));
  if (num_bytes > 0) std::memcpy(camera.params.data(), stmt.Blob(4), num_bytes);
  camera.has_prior_focal_length = stmt.Int64(5) != 0;
  return camera;
}

// SQLite stores NaN as NULL, so COLMAP's "no prior" (NaN) reads back as NULL.
template <int kSize>
std::optional<Eigen::Matrix<double, kSize, 1>> ReadOptionalVector(const Statement& stmt,
                                                                  int column) {
  Eigen::Matrix<double, kSize, 1> vector;
  for (int i = 0; i < kSize; ++i) {
    if (stmt.IsNull(column + i)) return std::nullopt;
    vector(i) = sqlite3_column_double(stmt.get(), column + i);
  }
  return vector;
}

DatabaseImage ReadImageRow(const Statement& stmt, bool has_prior_columns) {
  DatabaseImage image;
  image.image_id = static_cast<image_t>(stmt.Int64(0));
  const unsigned char* name = sqlite3_column_text(stmt.get(), 1);
  if (name == nullptr) stmt.Fail(StrCat("image ", image.image_id, " has no name"));
  image.name = reinterpret_cast<const char*>(name);
  image.camera_id = static_cast<camera_t>(stmt.Int64(2));
  if (has_prior_columns) {
    image.prior_qvec = ReadOptionalVector<4>(stmt, 3);
    image.prior_tvec = ReadOptionalVector<3>(stmt, 7);
  }
  return image;
}

std::string ImageColumns(bool has_prior_columns) {
  return has_prior_columns ? "image_id, name, camera_id, prior_qw, prior_qx, prior_qy, "
                             "prior_qz, prior_tx, prior_ty, prior_tz"
                           : "image_id, name, camera_id";
}

std::vector<ImagePairCount> ReadPairCounts(Database::Impl& impl, const std::string& table) {
  // pair_id is the rowid, so the rows come in increasing pair id order.
  Statement stmt(impl, StrCat("SELECT pair_id, rows FROM ", table, " WHERE rows > 0;"),
                 StrCat("cannot list pairs of ", table));
  std::vector<ImagePairCount> pairs;
  while (stmt.Step()) {
    ImagePairCount pair;
    pair.pair_id = static_cast<image_pair_t>(stmt.Int64(0));
    std::tie(pair.image_id1, pair.image_id2) = PairIdToImagePair(pair.pair_id);
    pair.count = static_cast<size_t>(stmt.Int64(1));
    pairs.push_back(pair);
  }
  return pairs;
}

}  // namespace

Camera Database::ReadCamera(camera_t camera_id) const {
  Statement stmt(*impl_,
                 "SELECT camera_id, model, width, height, params, prior_focal_length "
                 "FROM cameras WHERE camera_id=?;",
                 "cameras");
  stmt.BindInt64(1, camera_id);
  if (!stmt.Step()) stmt.Fail(StrCat("camera ", camera_id, " does not exist"));
  return ReadCameraRow(stmt);
}

std::vector<Camera> Database::ReadAllCameras() const {
  Statement stmt(*impl_,
                 "SELECT camera_id, model, width, height, params, prior_focal_length "
                 "FROM cameras;",
                 "cameras");
  std::vector<Camera> cameras;
  while (stmt.Step()) cameras.push_back(ReadCameraRow(stmt));
  return cameras;
}

DatabaseImage Database::ReadImage(image_t image_id) const {
  Statement stmt(
      *impl_,
      StrCat("SELECT ", ImageColumns(impl_->has_prior_columns), " FROM images WHERE image_id=?;"),
      "images");
  stmt.BindInt64(1, image_id);
  if (!stmt.Step()) stmt.Fail(StrCat("image ", image_id, " does not exist"));
  return ReadImageRow(stmt, impl_->has_prior_columns);
}

std::optional<DatabaseImage> Database::ReadImageWithName(const std::string& name) const {
  Statement stmt(
      *impl_,
      StrCat("SELECT ", ImageColumns(impl_->has_prior_columns), " FROM images WHERE name=?;"),
      "images");
  stmt.BindText(1, name);
  if (!stmt.Step()) return std::nullopt;
  return ReadImageRow(stmt, impl_->has_prior_columns);
}

std::vector<DatabaseImage> Database::ReadAllImages() const {
  Statement stmt(
      *impl_,
      StrCat("SELECT ", ImageColumns(impl_->has_prior_columns), " FROM images ORDER BY image_id;"),
      "images");
  std::vector<DatabaseImage> images;
  while (stmt.Step()) images.push_back(ReadImageRow(stmt, impl_->has_prior_columns));
  return images;
}

std::vector<image_t> Database::ReadAllImageIds() const {
  Statement stmt(*impl_, "SELECT image_id FROM images ORDER BY image_id;", "images");
  std::vector<image_t> image_ids;
  while (stmt.Step()) image_ids.push_back(static_cast<image_t>(stmt.Int64(0)));
  return image_ids;
}

FeatureKeypoints Database::ReadKeypoints(image_t image_id) const {
  Statement stmt(*impl_, "SELECT rows, cols, data FROM keypoints WHERE image_id=?;",
                 StrCat("keypoints of image ", image_id));
  stmt.BindInt64(1, image_id);
  FeatureKeypoints keypoints;
  if (!stmt.Step()) return keypoints;
  int64_t rows = 0;
  int64_t cols = 0;
  const std::vector<float> values = ReadMatrixBlob<float>(stmt, 0, &rows, &cols);
  if (rows == 0) return keypoints;
  if (cols != 2 && cols != 4 && cols != 6) {
    stmt.Fail(StrCat("keypoints have ", cols, " columns, expected 2, 4 or 6"));
  }
  keypoints.xy.resize(rows, 2);
  if (cols > 2) keypoints.affine.resize(rows, 4);
  for (int64_t i = 0; i < rows; ++i) {
    const float* row = values.data() + i * cols;
    keypoints.xy.row(i) << row[0], row[1];
    if (cols == 4) {
      // (x, y, scale, orientation) -> a scaled rotation, as COLMAP converts.
      const float c = row[2] * std::cos(row[3]);
      const float s = row[2] * std::sin(row[3]);
      keypoints.affine.row(i) << c, -s, s, c;
    } else if (cols == 6) {
      keypoints.affine.row(i) << row[2], row[3], row[4], row[5];
    }
  }
  return keypoints;
}

FeatureDescriptors Database::ReadDescriptors(image_t image_id) const {
  Statement stmt(*impl_, "SELECT rows, cols, data FROM descriptors WHERE image_id=?;",
                 StrCat("descriptors of image ", image_id));
  stmt.BindInt64(1, image_id);
  if (!stmt.Step()) return FeatureDescriptors();
  int64_t rows = 0;
  int64_t cols = 0;
  const std::vector<uint8_t> values = ReadMatrixBlob<uint8_t>(stmt, 0, &rows, &cols);
  FeatureDescriptors descriptors(rows, cols);
  if (!values.empty()) std::memcpy(descriptors.data(), values.data(), values.size());
  return descriptors;
}

FeatureMatches Database::ReadMatches(image_t image_id1, image_t image_id2) const {
  Statement stmt(*impl_, "SELECT rows, cols, data FROM matches WHERE pair_id=?;",
                 StrCat("matches of ", PairName(image_id1, image_id2)));
  stmt.BindInt64(1, ImagePairToPairId(image_id1, image_id2));
  if (!stmt.Step()) return FeatureMatches();
  FeatureMatches matches = ReadMatchesBlob(stmt, 0);
  if (SwapImagePair(image_id1, image_id2)) SwapMatchColumns(&matches);
  return matches;
}

TwoViewGeometry Database::ReadTwoViewGeometry(image_t image_id1, image_t image_id2) const {
  Statement stmt(*impl_,
                 "SELECT rows, cols, data, config, F, E, H, qvec, tvec FROM "
                 "two_view_geometries WHERE pair_id=?;",
                 StrCat("two_view_geometries of ", PairName(image_id1, image_id2)));
  stmt.BindInt64(1, ImagePairToPairId(image_id1, image_id2));
  TwoViewGeometry geometry;
  if (!stmt.Step()) return geometry;
  geometry.inlier_matches = ReadMatchesBlob(stmt, 0);
  geometry.config = static_cast<TwoViewGeometryConfig>(stmt.Int64(3));
  geometry.F = ReadFixedBlob<3, 3>(stmt, 4, "F");
  geometry.E = ReadFixedBlob<3, 3>(stmt, 5, "E");
  geometry.H = ReadFixedBlob<3, 3>(stmt, 6, "H");
  geometry.qvec = ReadFixedBlob<4, 1>(stmt, 7, "qvec");
  geometry.tvec = ReadFixedBlob<3, 1>(stmt, 8, "tvec");
  if (SwapImagePair(image_id1, image_id2)) return InvertTwoViewGeometry(geometry);
  return geometry;
}

std::vector<ImagePairCount> Database::ReadVerifiedImagePairs() const {
  return ReadPairCounts(*impl_, "two_view_geometries");
}

std::vector<ImagePairCount> Database::ReadMatchedImagePairs() const {
  return ReadPairCounts(*impl_, "matches");
}

}  // namespace anchorloc
