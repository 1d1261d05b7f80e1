// Internal to lib/scene: the SQLite side of Database (database.cc reads,
// database_write.cc writes): the connection with its cached statements, a
// statement wrapper, and the blob codecs of COLMAP's keypoints, descriptors,
// matches and two-view geometry columns.
#pragma once

#include <sqlite3.h>

#include <algorithm>
#include <cstring>
#include <filesystem>
#include <optional>
#include <string>
#include <unordered_map>
#include <vector>

#include <Eigen/Core>

#include "scene/database.h"
#include "util/error.h"

namespace anchorloc {

struct Database::Impl {
  std::filesystem::path path;
  Mode mode = Mode::kReadOnly;
  sqlite3* db = nullptr;
  bool has_prior_columns = false;
  std::unordered_map<std::string, sqlite3_stmt*> statements;

  ~Impl() {
    for (auto& [sql, stmt] : statements) sqlite3_finalize(stmt);
    if (db != nullptr) sqlite3_close_v2(db);
  }

  [[noreturn]] void ThrowSqlite(const std::string& context) const {
    ThrowError(path.string(), ": ", context, ": ", sqlite3_errmsg(db));
  }

  void Exec(const char* sql, const std::string& context) {
    char* message = nullptr;
    if (sqlite3_exec(db, sql, nullptr, nullptr, &message) != SQLITE_OK) {
      const std::string text = message != nullptr ? message : sqlite3_errmsg(db);
      sqlite3_free(message);
      ThrowError(path.string(), ": ", context, ": ", text);
    }
  }

  void RequireWritable(const char* what) const {
    if (mode != Mode::kReadWrite) {
      ThrowError(path.string(), ": cannot ", what, ": database is opened read-only");
    }
  }
};

namespace internal {

// A cached prepared statement; reset and unbound when this goes out of scope
// so the next use starts clean even after an exception.
class Statement {
 public:
  Statement(Database::Impl& impl, const std::string& sql, std::string context)
      : impl_(impl), context_(std::move(context)) {
    auto it = impl_.statements.find(sql);
    if (it == impl_.statements.end()) {
      sqlite3_stmt* stmt = nullptr;
      if (sqlite3_prepare_v2(impl_.db, sql.c_str(), -1, &stmt, nullptr) != SQLITE_OK) {
        impl_.ThrowSqlite(context_);
      }
      it = impl_.statements.emplace(sql, stmt).first;
    }
    stmt_ = it->second;
  }
  ~Statement() {
    sqlite3_reset(stmt_);
    sqlite3_clear_bindings(stmt_);
  }
  Statement(const Statement&) = delete;
  Statement& operator=(const Statement&) = delete;

  const std::string& context() const { return context_; }
  sqlite3_stmt* get() const { return stmt_; }

  void BindInt64(int index, int64_t value) { Check(sqlite3_bind_int64(stmt_, index, value)); }
  void BindDouble(int index, double value) { Check(sqlite3_bind_double(stmt_, index, value)); }
  void BindNull(int index) { Check(sqlite3_bind_null(stmt_, index)); }
  void BindText(int index, const std::string& text) {
    Check(sqlite3_bind_text(stmt_, index, text.data(), static_cast<int>(text.size()),
                            SQLITE_TRANSIENT));
  }
  // Binds NULL for an empty blob (as COLMAP does, binding a null pointer).
  void BindBlob(int index, const void* data, size_t num_bytes) {
    if (num_bytes == 0) return BindNull(index);
    Check(sqlite3_bind_blob64(stmt_, index, data, num_bytes, SQLITE_TRANSIENT));
  }

  // Steps once; true if a row is available, false when done; throws on error.
  bool Step() {
    const int rc = sqlite3_step(stmt_);
    if (rc == SQLITE_ROW) return true;
    if (rc == SQLITE_DONE) return false;
    impl_.ThrowSqlite(context_);
  }

  int64_t Int64(int column) const { return sqlite3_column_int64(stmt_, column); }
  bool IsNull(int column) const { return sqlite3_column_type(stmt_, column) == SQLITE_NULL; }
  size_t NumBytes(int column) const {
    return static_cast<size_t>(sqlite3_column_bytes(stmt_, column));
  }
  // Must be called after NumBytes for the same column (SQLite's rule).
  const void* Blob(int column) const { return sqlite3_column_blob(stmt_, column); }

  [[noreturn]] void Fail(const std::string& problem) const {
    ThrowError(impl_.path.string(), ": ", context_, ": ", problem);
  }

 private:
  void Check(int rc) {
    if (rc != SQLITE_OK) impl_.ThrowSqlite(context_);
  }

  Database::Impl& impl_;
  std::string context_;
  sqlite3_stmt* stmt_ = nullptr;
};

// Reads a (rows, cols, data) triple starting at `column` into a row-major
// buffer of Scalar, checking the blob holds exactly rows*cols*sizeof(Scalar).
template <typename Scalar>
std::vector<Scalar> ReadMatrixBlob(const Statement& stmt, int column, int64_t* rows,
                                   int64_t* cols) {
  *rows = stmt.Int64(column);
  *cols = stmt.Int64(column + 1);
  constexpr int64_t kMaxDim = int64_t{1} << 31;
  if (*rows < 0 || *cols < 0 || *rows >= kMaxDim || *cols >= kMaxDim) {
    stmt.Fail(StrCat("invalid blob shape rows=", *rows, " cols=", *cols));
  }
  const size_t expected = static_cast<size_t>(*rows) * static_cast<size_t>(*cols) * sizeof(Scalar);
  const size_t num_bytes = stmt.NumBytes(column + 2);
  if (num_bytes != expected) {
    stmt.Fail(StrCat("blob has ", num_bytes, " bytes, expected rows*cols*", sizeof(Scalar), " = ",
                     *rows, "*", *cols, "*", sizeof(Scalar), " = ", expected, " bytes"));
  }
  std::vector<Scalar> values(static_cast<size_t>(*rows * *cols));
  if (num_bytes > 0) std::memcpy(values.data(), stmt.Blob(column + 2), num_bytes);
  return values;
}

inline FeatureMatches ReadMatchesBlob(const Statement& stmt, int column) {
  int64_t rows = 0;
  int64_t cols = 0;
  const std::vector<uint32_t> values = ReadMatrixBlob<uint32_t>(stmt, column, &rows, &cols);
  if (rows > 0 && cols != 2) stmt.Fail(StrCat("matches have ", cols, " columns, expected 2"));
  FeatureMatches matches(rows, 2);
  if (rows > 0) std::memcpy(matches.data(), values.data(), values.size() * sizeof(uint32_t));
  return matches;
}

// A fixed-size blob of doubles stored row-major; nullopt if NULL or empty.
template <int kRows, int kCols>
std::optional<Eigen::Matrix<double, kRows, kCols>> ReadFixedBlob(const Statement& stmt, int column,
                                                                 const char* name) {
  const size_t num_bytes = stmt.NumBytes(column);
  if (num_bytes == 0) return std::nullopt;
  constexpr size_t kExpected = kRows * kCols * sizeof(double);
  if (num_bytes != kExpected) {
    stmt.Fail(StrCat(name, " blob has ", num_bytes, " bytes, expected ", kExpected));
  }
  Eigen::Matrix<double, kRows, kCols, (kCols == 1 ? Eigen::ColMajor : Eigen::RowMajor)> matrix;
  std::memcpy(matrix.data(), stmt.Blob(column), kExpected);
  return Eigen::Matrix<double, kRows, kCols>(matrix);
}

template <int kRows, int kCols>
void BindFixedBlob(Statement* stmt, int index,
                   const std::optional<Eigen::Matrix<double, kRows, kCols>>& matrix) {
  if (!matrix) return stmt->BindNull(index);
  const Eigen::Matrix<double, kRows, kCols, (kCols == 1 ? Eigen::ColMajor : Eigen::RowMajor)>
      row_major = *matrix;
  stmt->BindBlob(index, row_major.data(), sizeof(double) * kRows * kCols);
}

// Swaps the two columns of `matches`. An empty matrix has no data pointer, and
// taking its second column would offset a null pointer (undefined behaviour,
// found by test/fuzz/database_blobs_fuzzer.cc): COLMAP stores rows=0 for
// every pair that failed verification.
inline void SwapMatchColumns(FeatureMatches* matches) {
  if (matches->rows() > 0) matches->col(0).swap(matches->col(1));
}

// "pair ID (images A, B)" for messages.
inline std::string PairName(image_t image_id1, image_t image_id2) {
  return StrCat("pair ", ImagePairToPairId(image_id1, image_id2), " (images ",
                std::min(image_id1, image_id2), ", ", std::max(image_id1, image_id2), ")");
}

}  // namespace internal
}  // namespace anchorloc
