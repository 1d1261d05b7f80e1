// Database's writers: cameras, images, features, matches, two-view
// geometries, deletions and transactions (the readers are in database.cc).
#include <exception>

#include "scene/camera_models.h"
#include "scene/database.h"
#include "scene/database_sqlite.h"
#include "util/error.h"

namespace anchorloc {

using internal::BindFixedBlob;
using internal::PairName;
using internal::Statement;
using internal::SwapMatchColumns;

camera_t Database::WriteCamera(const Camera& camera, bool use_camera_id) {
  impl_->RequireWritable("write a camera");
  const std::string record =
      use_camera_id ? StrCat("cannot write camera ", camera.camera_id) : "cannot write camera";
  const size_t num_params = CameraModelNumParams(camera.model_id);
  if (camera.params.size() != num_params) {
    ThrowError(impl_->path.string(), ": ", record, ": ", camera.params.size(), " params, ",
               CameraModelName(camera.model_id), " needs ", num_params);
  }
  Statement stmt(*impl_,
                 "INSERT INTO cameras(camera_id, model, width, height, params, "
                 "prior_focal_length) VALUES(?, ?, ?, ?, ?, ?);",
                 record);
  if (use_camera_id) {
    stmt.BindInt64(1, camera.camera_id);
  } else {
    stmt.BindNull(1);
  }
  stmt.BindInt64(2, static_cast<int>(camera.model_id));
  stmt.BindInt64(3, static_cast<int64_t>(camera.width));
  stmt.BindInt64(4, static_cast<int64_t>(camera.height));
  stmt.BindBlob(5, camera.params.data(), camera.params.size() * sizeof(double));
  stmt.BindInt64(6, camera.has_prior_focal_length ? 1 : 0);
  stmt.Step();
  return static_cast<camera_t>(sqlite3_last_insert_rowid(impl_->db));
}

image_t Database::WriteImage(const DatabaseImage& image, bool use_image_id) {
  impl_->RequireWritable("write an image");
  const std::string record = StrCat("cannot write image '", image.name, "'");
  const bool has_prior = image.prior_qvec.has_value() || image.prior_tvec.has_value();
  if (has_prior && !impl_->has_prior_columns) {
    ThrowError(impl_->path.string(), ": ", record,
               ": table images has no prior_q*/prior_t* columns (newer COLMAP schema)");
  }
  Statement stmt(*impl_,
                 impl_->has_prior_columns
                     ? "INSERT INTO images(image_id, name, camera_id, prior_qw, prior_qx, "
                       "prior_qy, prior_qz, prior_tx, prior_ty, prior_tz) "
                       "VALUES(?, ?, ?, ?, ?, ?, ?, ?, ?, ?);"
                     : "INSERT INTO images(image_id, name, camera_id) VALUES(?, ?, ?);",
                 record);
  if (use_image_id) {
    stmt.BindInt64(1, image.image_id);
  } else {
    stmt.BindNull(1);
  }
  stmt.BindText(2, image.name);
  stmt.BindInt64(3, image.camera_id);
  if (impl_->has_prior_columns) {
    // Unset parts stay NULL, as COLMAP's NaN priors do.
    for (int i = 0; i < 4; ++i) {
      if (image.prior_qvec) stmt.BindDouble(4 + i, (*image.prior_qvec)(i));
    }
    for (int i = 0; i < 3; ++i) {
      if (image.prior_tvec) stmt.BindDouble(8 + i, (*image.prior_tvec)(i));
    }
  }
  stmt.Step();
  return static_cast<image_t>(sqlite3_last_insert_rowid(impl_->db));
}

namespace {

// Inserts one (id, rows, cols, data) row into keypoints/descriptors/matches.
void InsertMatrixRow(Database::Impl& impl, const std::string& table, const char* id_column,
                     int64_t id, int64_t rows, int64_t cols, const void* data, size_t num_bytes,
                     const std::string& record) {
  Statement stmt(
      impl,
      StrCat("INSERT INTO ", table, "(", id_column, ", rows, cols, data) VALUES(?, ?, ?, ?);"),
      record);
  stmt.BindInt64(1, id);
  stmt.BindInt64(2, rows);
  stmt.BindInt64(3, cols);
  stmt.BindBlob(4, data, num_bytes);
  stmt.Step();
}

}  // namespace

void Database::WriteKeypoints(image_t image_id, const FeatureKeypoints& keypoints) {
  impl_->RequireWritable("write keypoints");
  const std::string record = StrCat("cannot write keypoints of image ", image_id);
  const int64_t rows = keypoints.xy.rows();
  if (keypoints.HasAffineShape() && keypoints.affine.rows() != rows) {
    ThrowError(impl_->path.string(), ": ", record, ": ", rows, " positions but ",
               keypoints.affine.rows(), " affine shapes");
  }
  const int64_t cols = keypoints.HasAffineShape() ? 6 : 2;
  std::vector<float> values(static_cast<size_t>(rows * cols));
  for (int64_t i = 0; i < rows; ++i) {
    float* row = values.data() + i * cols;
    row[0] = keypoints.xy(i, 0);
    row[1] = keypoints.xy(i, 1);
    for (int j = 0; j < 4 && cols == 6; ++j) row[2 + j] = keypoints.affine(i, j);
  }
  InsertMatrixRow(*impl_, "keypoints", "image_id", image_id, rows, cols, values.data(),
                  values.size() * sizeof(float), record);
}

void Database::WriteDescriptors(image_t image_id, const FeatureDescriptors& descriptors) {
  impl_->RequireWritable("write descriptors");
  InsertMatrixRow(*impl_, "descriptors", "image_id", image_id, descriptors.rows(),
                  descriptors.cols(), descriptors.data(), descriptors.size(),
                  StrCat("cannot write descriptors of image ", image_id));
}

void Database::WriteMatches(image_t image_id1, image_t image_id2, const FeatureMatches& matches) {
  impl_->RequireWritable("write matches");
  FeatureMatches stored = matches;
  if (SwapImagePair(image_id1, image_id2)) SwapMatchColumns(&stored);
  InsertMatrixRow(*impl_, "matches", "pair_id", ImagePairToPairId(image_id1, image_id2),
                  stored.rows(), 2, stored.data(), stored.size() * sizeof(uint32_t),
                  StrCat("cannot write matches of ", PairName(image_id1, image_id2)));
}

void Database::WriteTwoViewGeometry(image_t image_id1, image_t image_id2,
                                    const TwoViewGeometry& geometry) {
  impl_->RequireWritable("write a two-view geometry");
  const TwoViewGeometry stored =
      SwapImagePair(image_id1, image_id2) ? InvertTwoViewGeometry(geometry) : geometry;
  Statement stmt(*impl_,
                 "INSERT INTO two_view_geometries(pair_id, rows, cols, data, config, F, E, "
                 "H, qvec, tvec) VALUES(?, ?, ?, ?, ?, ?, ?, ?, ?, ?);",
                 StrCat("cannot write two_view_geometries of ", PairName(image_id1, image_id2)));
  stmt.BindInt64(1, ImagePairToPairId(image_id1, image_id2));
  stmt.BindInt64(2, stored.inlier_matches.rows());
  stmt.BindInt64(3, 2);
  stmt.BindBlob(4, stored.inlier_matches.data(), stored.inlier_matches.size() * sizeof(uint32_t));
  stmt.BindInt64(5, static_cast<int>(stored.config));
  BindFixedBlob<3, 3>(&stmt, 6, stored.F);
  BindFixedBlob<3, 3>(&stmt, 7, stored.E);
  BindFixedBlob<3, 3>(&stmt, 8, stored.H);
  BindFixedBlob<4, 1>(&stmt, 9, stored.qvec);
  BindFixedBlob<3, 1>(&stmt, 10, stored.tvec);
  stmt.Step();
}

void Database::DeleteMatches(image_t image_id1, image_t image_id2) {
  impl_->RequireWritable("delete matches");
  Statement stmt(*impl_, "DELETE FROM matches WHERE pair_id=?;",
                 StrCat("cannot delete matches of ", PairName(image_id1, image_id2)));
  stmt.BindInt64(1, ImagePairToPairId(image_id1, image_id2));
  stmt.Step();
}

void Database::DeleteTwoViewGeometry(image_t image_id1, image_t image_id2) {
  impl_->RequireWritable("delete a two-view geometry");
  Statement stmt(*impl_, "DELETE FROM two_view_geometries WHERE pair_id=?;",
                 StrCat("cannot delete two_view_geometries of ", PairName(image_id1, image_id2)));
  stmt.BindInt64(1, ImagePairToPairId(image_id1, image_id2));
  stmt.Step();
}

void Database::BeginTransaction() { impl_->Exec("BEGIN;", "cannot begin transaction"); }
void Database::EndTransaction() { impl_->Exec("COMMIT;", "cannot commit transaction"); }
void Database::RollbackTransaction() { impl_->Exec("ROLLBACK;", "cannot roll back transaction"); }

DatabaseTransaction::DatabaseTransaction(Database* database)
    : database_(database), num_uncaught_exceptions_(std::uncaught_exceptions()) {
  database_->BeginTransaction();
}

DatabaseTransaction::~DatabaseTransaction() noexcept(false) {
  if (done_) return;
  if (std::uncaught_exceptions() > num_uncaught_exceptions_) {
    try {
      database_->RollbackTransaction();
    } catch (const Error&) {
      // Already unwinding: the original exception is the one to report.
    }
    return;
  }
  Commit();
}

void DatabaseTransaction::Commit() {
  done_ = true;
  database_->EndTransaction();
}

}  // namespace anchorloc
