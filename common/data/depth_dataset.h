#pragma once
// Depth-image datasets for VAE pretraining (DESIGN.md §9, thesis §6.1): frames collected by
// `navrl dataset` workers, stored as HDF5. HDF5 stays out of this header (pimpl) so that
// code passing frames around includes it cheaply.
//
// File layout (format "navrl-depth-v1"), the one place it is documented:
//   /depth_mm   uint16 [N][H][W]  depth in millimetres, row-major, row 0 at the top;
//                                 chunked (chunk_frames, H, W), shuffle + deflate 4,
//                                 first dimension unlimited
//   /level      int32  [N]        curriculum level of the world each frame was rendered in
//   root attributes: width, height (int32), preset (string), seed (uint64),
//                    levels (int32 array), max_range_m (double), created_by (string),
//                    worker_count (uint64), format = "navrl-depth-v1" (string)
// A normalised depth v in [0, 1] (sim/depth_camera.h: 1 = no return within range) is stored
// as round(v * max_range_m * 1000) mm; millimetres keep 16 bits enough for ranges up to
// 65.5 m and are what a real depth camera reports.
//
// The writer creates `<path>.partial` and renames it to `<path>` only after the last chunk
// and the "format" attribute are on disk, so `<path>` is either absent or complete: a
// crashed worker leaves no file a reader could mistake for a finished one.
//
// The reader is safe to use from several threads: Debian's libhdf5 is built thread-safe and
// serialises its calls.

#include <cstdint>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

namespace navrl::data {

// The value of the "format" attribute this code writes and accepts.
inline constexpr const char* kDepthDatasetFormat = "navrl-depth-v1";

struct DatasetMeta {
  int width = 0;   // [px]
  int height = 0;  // [px]
  std::string preset;
  std::uint64_t seed = 0;
  std::vector<int> levels;    // curriculum levels the frames were collected in
  double max_range_m = 10.0;  // depth that normalises to 1.0 [m] (thesis §6.1: D455 10 m)
  std::string created_by;     // e.g. "navrl dataset <version>"
  std::uint64_t worker_count = 1;
};

// A dataset file that cannot be created, read or trusted; the message names the file and
// what is wrong with it.
class DatasetError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Appends frames to a new dataset file. Frames are buffered and written one chunk at a
// time; close() writes the rest and makes the file visible under its name.
class DepthDatasetWriter {
 public:
  // Throws std::invalid_argument for a non-positive size, range or chunk_frames, and
  // DatasetError if the file cannot be created. An existing file at `path` is replaced
  // when close() succeeds.
  DepthDatasetWriter(const std::string& path, const DatasetMeta& meta, int chunk_frames = 64);
  // Calls close(); errors are reported on stderr because a destructor cannot throw, so call
  // close() yourself where a lost dataset matters.
  ~DepthDatasetWriter();
  DepthDatasetWriter(const DepthDatasetWriter&) = delete;
  DepthDatasetWriter& operator=(const DepthDatasetWriter&) = delete;

  // Appends one normalised image depth[height * width]. Values are clamped to [0, 1]
  // (nearer than the minimum range / beyond the maximum range); NaN is stored as 0, the
  // "no valid depth" of a real depth camera.
  void append(const float* depth, int level);
  // Appends one image in millimetres; values beyond max_range_m are clamped to it so that
  // every stored frame normalises into [0, 1].
  void append_mm(const std::uint16_t* depth_mm, int level);
  std::uint64_t frames() const;  // appended so far, including buffered ones
  // Flushes, finalises and renames the file; further appends throw std::logic_error.
  // Idempotent.
  void close();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// Opens a finished dataset and checks its layout against the description above.
class DepthDatasetReader {
 public:
  // Throws DatasetError naming the file and the problem: missing file, not HDF5,
  // truncated/corrupt, missing dataset or attribute, wrong shape or type, other format.
  explicit DepthDatasetReader(const std::string& path);
  ~DepthDatasetReader();
  DepthDatasetReader(const DepthDatasetReader&) = delete;
  DepthDatasetReader& operator=(const DepthDatasetReader&) = delete;

  const DatasetMeta& meta() const;
  std::uint64_t frames() const;
  // Frame `index` into out[height * width]. Indices at or past frames() throw
  // std::out_of_range; unreadable data throws DatasetError.
  void read(std::uint64_t index, float* out) const;  // normalised, in [0, 1]
  void read_mm(std::uint64_t index, std::uint16_t* out) const;
  // Frames [first, first + count) into out[count][height][width].
  //
  // Any read decompresses the whole chunk holding the frame; a cache of 4 chunks makes
  // in-order reads cheap, but frames drawn at random cost a chunk each (~10 ms for 64
  // frames at 480x270). Shuffle chunk-aligned batches in memory, or write with a smaller
  // chunk_frames, for random access.
  void read_batch(std::uint64_t first, std::uint64_t count, float* out) const;
  void read_mm_batch(std::uint64_t first, std::uint64_t count, std::uint16_t* out) const;
  int level(std::uint64_t index) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// Concatenates dataset files, in order, into `output` (used to merge the workers' outputs).
// All inputs must agree on width, height and max_range_m, else DatasetError. The output
// takes preset, seed and created_by from the first input, the sorted union of their levels
// and the sum of their worker counts.
void merge_datasets(const std::vector<std::string>& inputs, const std::string& output);

}  // namespace navrl::data
