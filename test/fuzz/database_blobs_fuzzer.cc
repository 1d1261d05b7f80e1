// Fuzzes the decoding of database.db rows: the keypoints, descriptors,
// matches and two_view_geometries blobs and the camera params blob. The
// decoding lives inside Database's readers, so each input is stored with raw
// SQLite into a COLMAP-schema database in a scratch folder and read back with
// Database::Read*.
//
// Input: byte 0 picks the table (% 5: keypoints, descriptors, matches,
// two_view_geometries, cameras); then little-endian fields (missing bytes
// read as 0):
//   tables 0-3: int64 rows, int64 cols; table 3 then has int32 config and
//               five uint8 sizes of the F, E, H, qvec, tvec blobs, which
//               follow the data blob's end; the rest is the data blob.
//   table 4:    int32 model, int64 width, int64 height, uint8 prior flag; the
//               rest is the params blob.
#include <sqlite3.h>

#include <algorithm>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>

#include "fuzz_support.h"
#include "scene/database.h"
#include "util/error.h"

namespace {

using namespace anchorloc;

// Reads little-endian fields off the front of the input.
class Cursor {
 public:
  Cursor(const uint8_t* data, size_t size) : data_(data), size_(size) {}

  template <typename T>
  T Take() {
    T value{};
    const size_t n = std::min(sizeof(T), size_ - offset_);
    std::memcpy(&value, data_ + offset_, n);  // the machines we run on are little-endian
    offset_ += n;
    return value;
  }
  const uint8_t* rest() const { return data_ + offset_; }
  size_t rest_size() const { return size_ - offset_; }

 private:
  const uint8_t* data_;
  size_t size_;
  size_t offset_ = 0;
};

void CheckSqlite(sqlite3* db, int rc) {
  if (rc != SQLITE_OK && rc != SQLITE_DONE && rc != SQLITE_ROW) {
    std::fprintf(stderr, "fuzz harness sqlite: %s\n", sqlite3_errmsg(db));
    std::abort();
  }
}

// The scratch database (camera 1, images 1 and 2) and a raw connection to it.
struct Fixture {
  std::filesystem::path path = fuzz::ScratchDir() / "database.db";
  Database database;
  sqlite3* raw = nullptr;

  Fixture() : database(Init(path), Database::Mode::kReadWrite) {
    CheckSqlite(nullptr, sqlite3_open(path.c_str(), &raw));
  }

  static const std::filesystem::path& Init(const std::filesystem::path& path) {
    std::filesystem::remove(path);
    Database database(path, Database::Mode::kReadWrite);
    Camera camera;
    camera.model_id = CameraModelId::kSimpleRadial;
    camera.width = 64;
    camera.height = 48;
    camera.params = {50.0, 32.0, 24.0, 0.0};
    const camera_t camera_id = database.WriteCamera(camera);
    for (const char* name : {"a.png", "b.png"}) {
      DatabaseImage image;
      image.name = name;
      image.camera_id = camera_id;
      database.WriteImage(image);
    }
    return path;
  }

  // Runs `sql` with the given integer and blob bindings (in order).
  void Exec(const char* sql, std::initializer_list<int64_t> ints,
            std::initializer_list<std::pair<const uint8_t*, size_t>> blobs) {
    sqlite3_stmt* stmt = nullptr;
    CheckSqlite(raw, sqlite3_prepare_v2(raw, sql, -1, &stmt, nullptr));
    int index = 1;
    for (const int64_t value : ints) CheckSqlite(raw, sqlite3_bind_int64(stmt, index++, value));
    for (const auto& [data, size] : blobs) {
      // Empty blobs are stored as NULL, as COLMAP stores them.
      if (size == 0) {
        CheckSqlite(raw, sqlite3_bind_null(stmt, index++));
      } else {
        CheckSqlite(raw, sqlite3_bind_blob64(stmt, index++, data, size, SQLITE_STATIC));
      }
    }
    CheckSqlite(raw, sqlite3_step(stmt));
    sqlite3_finalize(stmt);
  }
};

const int64_t kPairId = static_cast<int64_t>(ImagePairToPairId(1, 2));

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static Fixture* fixture = new Fixture();  // kept until exit, like the fuzzer's state
  if (size == 0) return 0;
  Cursor cursor(data + 1, size - 1);
  const int table = data[0] % 5;
  try {
    if (table == 4) {
      const int64_t model = cursor.Take<int32_t>();
      const int64_t width = cursor.Take<int64_t>();
      const int64_t height = cursor.Take<int64_t>();
      const int64_t prior = cursor.Take<uint8_t>();
      fixture->Exec(
          "INSERT OR REPLACE INTO cameras (camera_id, model, width, height, prior_focal_length,"
          " params) VALUES (2, ?, ?, ?, ?, ?);",
          {model, width, height, prior}, {{cursor.rest(), cursor.rest_size()}});
      (void)fixture->database.ReadCamera(2);
      (void)fixture->database.ReadAllCameras();
      return 0;
    }
    const int64_t rows = cursor.Take<int64_t>();
    const int64_t cols = cursor.Take<int64_t>();
    if (table == 0) {
      fixture->Exec("INSERT OR REPLACE INTO keypoints VALUES (1, ?, ?, ?);", {rows, cols},
                    {{cursor.rest(), cursor.rest_size()}});
      (void)fixture->database.ReadKeypoints(1);
      (void)fixture->database.NumKeypoints(1);
    } else if (table == 1) {
      fixture->Exec("INSERT OR REPLACE INTO descriptors VALUES (1, ?, ?, ?);", {rows, cols},
                    {{cursor.rest(), cursor.rest_size()}});
      (void)fixture->database.ReadDescriptors(1);
    } else if (table == 2) {
      fixture->Exec("INSERT OR REPLACE INTO matches VALUES (?, ?, ?, ?);", {kPairId, rows, cols},
                    {{cursor.rest(), cursor.rest_size()}});
      (void)fixture->database.ReadMatches(1, 2);
      (void)fixture->database.ReadMatches(2, 1);
      (void)fixture->database.ReadMatchedImagePairs();
    } else {
      const int64_t config = cursor.Take<int32_t>();
      size_t sizes[5];
      for (size_t& blob_size : sizes) blob_size = cursor.Take<uint8_t>();
      // The fixed-size blobs are cut from the end of the input.
      const uint8_t* end = cursor.rest() + cursor.rest_size();
      std::pair<const uint8_t*, size_t> blobs[5];
      size_t data_size = cursor.rest_size();
      for (int i = 4; i >= 0; --i) {
        const size_t n = std::min(sizes[i], data_size);
        data_size -= n;
        end -= n;
        blobs[i] = {end, n};
      }
      fixture->Exec(
          "INSERT OR REPLACE INTO two_view_geometries (pair_id, rows, cols, config, data, F, E,"
          " H, qvec, tvec) VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?);",
          {kPairId, rows, cols, config},
          {{cursor.rest(), data_size}, blobs[0], blobs[1], blobs[2], blobs[3], blobs[4]});
      (void)fixture->database.ReadTwoViewGeometry(1, 2);
      (void)fixture->database.ReadTwoViewGeometry(2, 1);
      (void)fixture->database.ReadVerifiedImagePairs();
    }
  } catch (const Error&) {
  }
  return 0;
}
