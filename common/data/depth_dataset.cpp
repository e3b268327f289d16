#include "data/depth_dataset.h"

#include <H5Cpp.h>
#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <exception>
#include <filesystem>
#include <limits>
#include <optional>
#include <set>
#include <system_error>

namespace navrl::data {
namespace {

namespace fs = std::filesystem;

constexpr const char* kDepthName = "depth_mm";
constexpr const char* kLevelName = "level";
constexpr const char* kPartialSuffix = ".partial";
constexpr int kDeflateLevel = 4;
constexpr double kMmPerM = 1000.0;
constexpr std::uint16_t kMaxStorableMm = std::numeric_limits<std::uint16_t>::max();
// /level holds 4 bytes per frame; 16 KiB chunks keep its chunk index small for 200k frames.
constexpr hsize_t kLevelChunkFrames = 4096;
// HDF5 refuses chunks of 4 GiB or more.
constexpr std::uint64_t kMaxChunkBytes = (std::uint64_t{1} << 32) - 1;
// The reader's chunk cache holds this many /depth_mm chunks so that a pass over the file
// decompresses each chunk once: HDF5's default 1 MiB cache is smaller than one 64-frame
// chunk at both presets' sizes, and a chunk that does not fit is decompressed again for
// every frame read from it.
constexpr std::size_t kCachedChunks = 4;
constexpr std::size_t kCacheSlots = 521;  // a prime well above kCachedChunks (H5Pset_chunk_cache)
constexpr double kCacheEvictFullyRead = 1.0;
// Largest uint16 scratch read_batch() uses per HDF5 read.
constexpr std::uint64_t kReadPieceBytes = std::uint64_t{4} << 20;
// Frames per read when merging: one default chunk, so memory stays small.
constexpr std::uint64_t kMergeBatchFrames = 64;

// HDF5 prints its error stack to stderr on every failure; we report DatasetError instead.
// Thread-safe HDF5 builds keep this setting per thread, hence once per thread.
void quiet_hdf5() {
  thread_local bool quiet = false;
  if (!quiet) {
    H5::Exception::dontPrint();
    quiet = true;
  }
}

herr_t keep_innermost(unsigned n, const H5E_error2_t* err, void* data) {
  if (n == 0 && err->desc != nullptr) *static_cast<std::string*>(data) = err->desc;
  return 0;
}

// What HDF5 says went wrong: the C++ wrapper's function and message, plus the innermost
// entry of the error stack when it is still there, which is the informative one (e.g.
// "truncated file: eof = 1180, sblock->base_addr = 0, stored_eof = 2360").
std::string describe(const H5::Exception& e) {
  std::string innermost;
  H5Ewalk2(H5E_DEFAULT, H5E_WALK_UPWARD, keep_innermost, &innermost);
  std::string s =
      e.getFuncName().empty() ? e.getDetailMsg() : e.getFuncName() + ": " + e.getDetailMsg();
  if (!innermost.empty()) s += " (" + innermost + ")";
  return s;
}

[[noreturn]] void fail(const std::string& path, const std::string& what) {
  throw DatasetError("depth dataset '" + path + "': " + what);
}

std::string dims_text(hsize_t h, hsize_t w) { return std::to_string(w) + "x" + std::to_string(h); }

const char* class_name(H5T_class_t c) {
  switch (c) {
    case H5T_INTEGER:
      return "integer";
    case H5T_FLOAT:
      return "float";
    case H5T_STRING:
      return "string";
    default:
      return "other";
  }
}

// ---- attributes ----------------------------------------------------------------------

void write_string(const H5::H5File& f, const char* name, const std::string& value) {
  // Variable-length UTF-8 so that empty strings are representable and h5py reads str.
  H5::StrType type(H5::PredType::C_S1, H5T_VARIABLE);
  type.setCset(H5T_CSET_UTF8);
  f.createAttribute(name, type, H5::DataSpace(H5S_SCALAR)).write(type, value);
}

template <class T>
void write_scalar(const H5::H5File& f, const char* name, const H5::PredType& file_type,
                  const H5::PredType& mem_type, T value) {
  f.createAttribute(name, file_type, H5::DataSpace(H5S_SCALAR)).write(mem_type, &value);
}

void write_int_array(const H5::H5File& f, const char* name, const std::vector<int>& values) {
  const std::vector<std::int32_t> v32(values.begin(), values.end());
  const hsize_t n = v32.size();
  // A zero-length simple dataspace is legal; a null dataspace would read back differently.
  H5::Attribute a = f.createAttribute(name, H5::PredType::STD_I32LE, H5::DataSpace(1, &n));
  if (n > 0) a.write(H5::PredType::NATIVE_INT32, v32.data());
}

void write_meta(const H5::H5File& f, const DatasetMeta& m) {
  write_scalar<std::int32_t>(f, "width", H5::PredType::STD_I32LE, H5::PredType::NATIVE_INT32,
                             m.width);
  write_scalar<std::int32_t>(f, "height", H5::PredType::STD_I32LE, H5::PredType::NATIVE_INT32,
                             m.height);
  write_string(f, "preset", m.preset);
  write_scalar<std::uint64_t>(f, "seed", H5::PredType::STD_U64LE, H5::PredType::NATIVE_UINT64,
                              m.seed);
  write_int_array(f, "levels", m.levels);
  write_scalar<double>(f, "max_range_m", H5::PredType::IEEE_F64LE, H5::PredType::NATIVE_DOUBLE,
                       m.max_range_m);
  write_string(f, "created_by", m.created_by);
  write_scalar<std::uint64_t>(f, "worker_count", H5::PredType::STD_U64LE,
                              H5::PredType::NATIVE_UINT64, m.worker_count);
}

H5::Attribute open_attr(const H5::H5File& f, const std::string& path, const std::string& name,
                        H5T_class_t expected) {
  if (!f.attrExists(name)) fail(path, "missing root attribute '" + name + "'");
  H5::Attribute a = f.openAttribute(name);
  if (a.getTypeClass() != expected) {
    fail(path, "root attribute '" + name + "' is of type " + class_name(a.getTypeClass()) +
                   ", expected " + class_name(expected));
  }
  return a;
}

template <class T>
T read_scalar(const H5::H5File& f, const std::string& path, const std::string& name,
              H5T_class_t expected, const H5::PredType& mem_type) {
  H5::Attribute a = open_attr(f, path, name, expected);
  if (a.getSpace().getSimpleExtentNpoints() != 1) {
    fail(path, "root attribute '" + name + "' must hold one value");
  }
  T value{};
  a.read(mem_type, &value);
  return value;
}

std::string read_string(const H5::H5File& f, const std::string& path, const std::string& name) {
  H5::Attribute a = open_attr(f, path, name, H5T_STRING);
  if (a.getSpace().getSimpleExtentNpoints() != 1) {
    fail(path, "root attribute '" + name + "' must hold one string");
  }
  std::string value;
  a.read(a.getStrType(), value);  // handles fixed- and variable-length strings
  // Fixed-length strings written by other tools may carry their NUL padding.
  value.erase(std::find(value.begin(), value.end(), '\0'), value.end());
  return value;
}

int read_size(const H5::H5File& f, const std::string& path, const char* name) {
  const auto v = read_scalar<std::int64_t>(f, path, name, H5T_INTEGER, H5::PredType::NATIVE_INT64);
  if (v <= 0 || v > std::numeric_limits<int>::max()) {
    fail(path, std::string("root attribute '") + name + "' = " + std::to_string(v) +
                   " is not a positive image size");
  }
  return static_cast<int>(v);
}

DatasetMeta read_meta(const H5::H5File& f, const std::string& path) {
  DatasetMeta m;
  m.width = read_size(f, path, "width");
  m.height = read_size(f, path, "height");
  m.preset = read_string(f, path, "preset");
  m.seed = read_scalar<std::uint64_t>(f, path, "seed", H5T_INTEGER, H5::PredType::NATIVE_UINT64);
  {
    H5::Attribute a = open_attr(f, path, "levels", H5T_INTEGER);
    const hssize_t n = a.getSpace().getSimpleExtentNpoints();
    std::vector<std::int32_t> v32(static_cast<std::size_t>(std::max<hssize_t>(n, 0)));
    if (!v32.empty()) a.read(H5::PredType::NATIVE_INT32, v32.data());
    m.levels.assign(v32.begin(), v32.end());
  }
  m.max_range_m =
      read_scalar<double>(f, path, "max_range_m", H5T_FLOAT, H5::PredType::NATIVE_DOUBLE);
  if (!(std::isfinite(m.max_range_m) && m.max_range_m > 0)) {
    fail(path, "root attribute 'max_range_m' = " + std::to_string(m.max_range_m) +
                   " is not a positive range");
  }
  m.created_by = read_string(f, path, "created_by");
  m.worker_count =
      read_scalar<std::uint64_t>(f, path, "worker_count", H5T_INTEGER, H5::PredType::NATIVE_UINT64);
  return m;
}

// ---- datasets ------------------------------------------------------------------------

H5::DataSet create_extendable(const H5::H5File& f, const char* name, const H5::PredType& type,
                              int rank, const hsize_t* frame_dims, hsize_t chunk_frames) {
  hsize_t dims[3] = {0, 0, 0}, max_dims[3] = {H5S_UNLIMITED, 0, 0}, chunk[3] = {chunk_frames, 0, 0};
  for (int i = 1; i < rank; ++i) dims[i] = max_dims[i] = chunk[i] = frame_dims[i - 1];
  H5::DSetCreatPropList props;
  props.setChunk(rank, chunk);
  // Shuffle groups the high and low bytes of neighbouring pixels, which deflate then finds
  // as long runs in smooth depth images.
  props.setShuffle();
  props.setDeflate(kDeflateLevel);
  // No creation/modification times in the object headers (HDF5 records them by default),
  // so the same frames give the same bytes and a dataset's sha256 identifies its content
  // (deploy/models/README.md quotes them).
  H5Pset_obj_track_times(props.getId(), false);
  return f.createDataSet(name, type, H5::DataSpace(rank, dims, max_dims), props);
}

// Writes `count` rows of `row_elems` values from `data` at row `first` of the 1- or 3-d
// dataset `ds`, after growing it to first + count rows.
void write_rows(const H5::DataSet& ds, const H5::PredType& mem_type, const void* data,
                hsize_t first, hsize_t count) {
  hsize_t dims[3];
  const int rank = ds.getSpace().getSimpleExtentDims(dims);
  hsize_t start[3] = {first, 0, 0};
  dims[0] = first + count;
  ds.extend(dims);
  H5::DataSpace file_space = ds.getSpace();
  dims[0] = count;
  file_space.selectHyperslab(H5S_SELECT_SET, dims, start);
  ds.write(data, mem_type, H5::DataSpace(rank, dims), file_space);
}

void check_integer(const std::string& path, const H5::DataSet& ds, const char* name,
                   std::size_t bytes, H5T_sign_t sign, const char* expected) {
  bool ok = ds.getTypeClass() == H5T_INTEGER;
  if (ok) {
    const H5::IntType t = ds.getIntType();
    ok = t.getSize() == bytes && t.getSign() == sign;
  }
  if (!ok) fail(path, std::string("/") + name + " is not " + expected);
}

H5::DataSet open_dataset(const H5::H5File& f, const std::string& path, const char* name,
                         const H5::DSetAccPropList& access = H5::DSetAccPropList::DEFAULT) {
  if (!f.nameExists(name) || f.childObjType(name) != H5O_TYPE_DATASET) {
    fail(path, std::string("missing dataset /") + name);
  }
  return f.openDataSet(name, access);
}

void sync_to_disk(const std::string& file) {
  // HDF5 leaves the data in the page cache; the rename that publishes the file must not
  // reach the disk before the data does.
  const int fd = ::open(file.c_str(), O_RDONLY);
  if (fd < 0) return;
  ::fsync(fd);
  ::close(fd);
}

}  // namespace

// ---- writer --------------------------------------------------------------------------

struct DepthDatasetWriter::Impl {
  std::string path;
  std::string partial_path;
  DatasetMeta meta;
  hsize_t chunk_frames = 0;
  std::size_t frame_px = 0;
  std::uint16_t max_mm = 0;  // max_range_m in mm, capped to what uint16 holds
  double mm_per_unit = 0;    // normalised 1.0 in mm
  int uncaught_at_start = 0;
  std::optional<H5::H5File> file;  // H5File is not assignable, so it is emplaced
  H5::DataSet depth;
  H5::DataSet level;
  std::vector<std::uint16_t> depth_buf;  // [chunk_frames][height][width]
  std::vector<std::int32_t> level_buf;   // [chunk_frames]
  std::size_t buffered = 0;
  std::uint64_t written = 0;
  bool open = false;

  std::uint16_t* next_frame() {
    if (!open) throw std::logic_error("depth dataset '" + path + "': append after close()");
    return depth_buf.data() + buffered * frame_px;
  }

  void commit(int frame_level) {
    level_buf[buffered++] = frame_level;
    if (buffered == chunk_frames) flush();
  }

  // Writes the buffered frames as (part of) one chunk. /level is extended together with
  // /depth_mm so the two lengths agree after every flush.
  void flush() {
    if (buffered == 0) return;
    try {
      write_rows(depth, H5::PredType::NATIVE_UINT16, depth_buf.data(), written, buffered);
      write_rows(level, H5::PredType::NATIVE_INT32, level_buf.data(), written, buffered);
    } catch (const H5::Exception& e) {
      const std::string what = describe(e);
      discard();
      fail(path, "cannot write frames " + std::to_string(written) + ".." +
                     std::to_string(written + buffered) + ": " + what);
    }
    written += buffered;
    buffered = 0;
  }

  // Drops the unfinished file, so that nothing is published under `path`.
  void discard() {
    open = false;
    try {
      depth.close();
      level.close();
      if (file) file->close();
    } catch (const H5::Exception&) {
      // The file is being thrown away; what HDF5 thinks of it no longer matters.
    }
    std::error_code ec;
    fs::remove(partial_path, ec);
  }

  void finish() {
    if (!open) return;
    flush();
    try {
      // Written last: a file that has it was finished by its writer.
      write_string(*file, "format", kDepthDatasetFormat);
      depth.close();
      level.close();
      file->close();
    } catch (const H5::Exception& e) {
      const std::string what = describe(e);
      discard();
      fail(path, "cannot finish '" + partial_path + "': " + what);
    }
    open = false;
    sync_to_disk(partial_path);
    std::error_code ec;
    fs::rename(partial_path, path, ec);
    if (ec) {
      fs::remove(partial_path, ec);
      fail(path, "cannot rename '" + partial_path + "' to it: " + ec.message());
    }
  }
};

DepthDatasetWriter::DepthDatasetWriter(const std::string& path, const DatasetMeta& meta,
                                       int chunk_frames)
    : impl_(std::make_unique<Impl>()) {
  const auto bad = [&](const std::string& what) {
    throw std::invalid_argument("depth dataset '" + path + "': " + what);
  };
  if (meta.width <= 0 || meta.height <= 0) {
    bad("image size " + std::to_string(meta.width) + "x" + std::to_string(meta.height) +
        " must be positive");
  }
  if (!(std::isfinite(meta.max_range_m) && meta.max_range_m > 0)) {
    bad("max_range_m = " + std::to_string(meta.max_range_m) + " must be positive");
  }
  const std::size_t frame_px = static_cast<std::size_t>(meta.width) * meta.height;
  if (chunk_frames <= 0 || frame_px * sizeof(std::uint16_t) * chunk_frames > kMaxChunkBytes) {
    bad("chunk_frames = " + std::to_string(chunk_frames) +
        " must be positive and keep a chunk under 4 GiB");
  }
  quiet_hdf5();

  Impl& d = *impl_;
  d.path = path;
  d.partial_path = path + kPartialSuffix;
  d.meta = meta;
  d.chunk_frames = static_cast<hsize_t>(chunk_frames);
  d.frame_px = frame_px;
  d.mm_per_unit = meta.max_range_m * kMmPerM;
  d.max_mm =
      static_cast<std::uint16_t>(std::min<double>(std::round(d.mm_per_unit), kMaxStorableMm));
  d.uncaught_at_start = std::uncaught_exceptions();
  d.depth_buf.resize(frame_px * d.chunk_frames);
  d.level_buf.resize(d.chunk_frames);
  try {
    d.file.emplace(d.partial_path, H5F_ACC_TRUNC);
    const hsize_t frame_dims[2] = {static_cast<hsize_t>(meta.height),
                                   static_cast<hsize_t>(meta.width)};
    d.depth = create_extendable(*d.file, kDepthName, H5::PredType::STD_U16LE, 3, frame_dims,
                                d.chunk_frames);
    d.level = create_extendable(*d.file, kLevelName, H5::PredType::STD_I32LE, 1, frame_dims,
                                kLevelChunkFrames);
    write_meta(*d.file, meta);
  } catch (const H5::Exception& e) {
    const std::string what = describe(e);
    d.discard();
    fail(path, "cannot create '" + d.partial_path + "': " + what);
  }
  d.open = true;
}

DepthDatasetWriter::~DepthDatasetWriter() {
  if (!impl_->open) return;
  if (std::uncaught_exceptions() > impl_->uncaught_at_start) {
    // Unwinding from an error: the frames so far are not the dataset the caller meant to
    // write, so nothing is published.
    impl_->discard();
    std::fprintf(stderr, "navrl: depth dataset '%s' discarded (error while writing)\n",
                 impl_->path.c_str());
    return;
  }
  try {
    impl_->finish();
  } catch (const std::exception& e) {
    std::fprintf(stderr, "navrl: %s\n", e.what());
  }
}

void DepthDatasetWriter::append(const float* depth, int level) {
  Impl& d = *impl_;
  std::uint16_t* out = d.next_frame();
  const double scale = d.mm_per_unit;
  const double max_mm = d.max_mm;
  for (std::size_t i = 0; i < d.frame_px; ++i) {
    // !(v > 0) also catches NaN; x + 0.5 truncated is round() for x >= 0.
    const float v = depth[i];
    const double mm = v > 0.0f ? std::min(std::min(v, 1.0f) * scale, max_mm) : 0.0;
    out[i] = static_cast<std::uint16_t>(mm + 0.5);
  }
  d.commit(level);
}

void DepthDatasetWriter::append_mm(const std::uint16_t* depth_mm, int level) {
  Impl& d = *impl_;
  std::uint16_t* out = d.next_frame();
  const std::uint16_t max_mm = d.max_mm;
  for (std::size_t i = 0; i < d.frame_px; ++i) out[i] = std::min(depth_mm[i], max_mm);
  d.commit(level);
}

std::uint64_t DepthDatasetWriter::frames() const { return impl_->written + impl_->buffered; }

void DepthDatasetWriter::close() { impl_->finish(); }

// ---- reader --------------------------------------------------------------------------

struct DepthDatasetReader::Impl {
  std::string path;
  DatasetMeta meta;
  std::uint64_t frames = 0;
  std::size_t frame_px = 0;
  float to_normalised = 0;  // 1 / (max_range_m in mm)
  H5::H5File file;
  H5::DataSet depth;
  std::vector<std::int32_t> levels;  // /level, read once: it is 4 bytes per frame

  void check_range(std::uint64_t first, std::uint64_t count) const {
    if (first > frames || count > frames - first) {
      throw std::out_of_range("depth dataset '" + path + "': frames [" + std::to_string(first) +
                              ", " + std::to_string(first + count) + ") outside [0, " +
                              std::to_string(frames) + ")");
    }
  }

  // Frames [first, first + count) converted by HDF5 to `mem_type` into `out`.
  void read_rows(std::uint64_t first, std::uint64_t count, const H5::PredType& mem_type,
                 void* out) const {
    check_range(first, count);
    if (count == 0) return;
    quiet_hdf5();
    try {
      const hsize_t start[3] = {first, 0, 0};
      const hsize_t rows[3] = {count, static_cast<hsize_t>(meta.height),
                               static_cast<hsize_t>(meta.width)};
      H5::DataSpace file_space = depth.getSpace();
      file_space.selectHyperslab(H5S_SELECT_SET, rows, start);
      depth.read(out, mem_type, H5::DataSpace(3, rows), file_space);
    } catch (const H5::Exception& e) {
      fail(path, "cannot read frames " + std::to_string(first) + ".." +
                     std::to_string(first + count) + " (corrupt file?): " + describe(e));
    }
  }

  void open(const std::string& file_path) {
    path = file_path;
    std::error_code ec;
    if (!fs::exists(path, ec)) fail(path, "no such file");
    if (fs::is_directory(path, ec)) fail(path, "is a directory, not a file");
    bool is_hdf5 = false;
    try {
      is_hdf5 = H5::H5File::isHdf5(path);
    } catch (const H5::Exception& e) {
      fail(path, "cannot be read: " + describe(e));
    }
    if (!is_hdf5) fail(path, "not an HDF5 file (no HDF5 signature)");
    try {
      file.openFile(path, H5F_ACC_RDONLY);
    } catch (const H5::Exception& e) {
      fail(path, "truncated or corrupt HDF5 file: " + describe(e));
    }
    try {
      validate();
    } catch (const H5::Exception& e) {
      fail(path, "corrupt HDF5 file: " + describe(e));
    }
  }

  void validate() {
    if (!file.attrExists("format")) {
      fail(path, std::string("no 'format' attribute: not a navrl depth dataset, or its writer "
                             "did not finish (expected format '") +
                     kDepthDatasetFormat + "')");
    }
    const std::string format = read_string(file, path, "format");
    if (format != kDepthDatasetFormat) {
      fail(path, "format is '" + format + "', expected '" + kDepthDatasetFormat + "'");
    }
    meta = read_meta(file, path);
    frame_px = static_cast<std::size_t>(meta.width) * meta.height;
    to_normalised = static_cast<float>(1.0 / (meta.max_range_m * kMmPerM));

    depth = open_dataset(file, path, kDepthName);
    check_integer(path, depth, kDepthName, 2, H5T_SGN_NONE, "uint16");
    hsize_t dims[3] = {0, 0, 0};
    H5::DataSpace space = depth.getSpace();
    if (space.getSimpleExtentNdims() != 3) {
      fail(path, "/depth_mm has rank " + std::to_string(space.getSimpleExtentNdims()) +
                     ", expected 3 (frames, height, width)");
    }
    space.getSimpleExtentDims(dims);
    if (dims[1] != static_cast<hsize_t>(meta.height) ||
        dims[2] != static_cast<hsize_t>(meta.width)) {
      fail(path, "/depth_mm frames are " + dims_text(dims[1], dims[2]) +
                     " but the attributes say " + dims_text(meta.height, meta.width));
    }
    frames = dims[0];

    // Reopened with a cache that holds whole chunks (see kCachedChunks).
    const H5::DSetCreatPropList create = depth.getCreatePlist();
    if (create.getLayout() == H5D_CHUNKED) {
      hsize_t chunk[3] = {1, 1, 1};
      create.getChunk(3, chunk);
      const std::size_t chunk_bytes = chunk[0] * chunk[1] * chunk[2] * sizeof(std::uint16_t);
      H5::DSetAccPropList access;
      access.setChunkCache(kCacheSlots, kCachedChunks * chunk_bytes, kCacheEvictFullyRead);
      depth.close();
      depth = file.openDataSet(kDepthName, access);
    }

    H5::DataSet level = open_dataset(file, path, kLevelName);
    check_integer(path, level, kLevelName, 4, H5T_SGN_2, "int32");
    H5::DataSpace level_space = level.getSpace();
    hsize_t level_dims[1] = {0};
    if (level_space.getSimpleExtentNdims() != 1) fail(path, "/level is not one-dimensional");
    level_space.getSimpleExtentDims(level_dims);
    if (level_dims[0] != frames) {
      fail(path, "/level has " + std::to_string(level_dims[0]) + " entries but /depth_mm has " +
                     std::to_string(frames) + " frames");
    }
    levels.resize(frames);
    if (frames > 0) level.read(levels.data(), H5::PredType::NATIVE_INT32);
  }
};

DepthDatasetReader::DepthDatasetReader(const std::string& path) : impl_(std::make_unique<Impl>()) {
  quiet_hdf5();
  impl_->open(path);
}

DepthDatasetReader::~DepthDatasetReader() = default;

const DatasetMeta& DepthDatasetReader::meta() const { return impl_->meta; }

std::uint64_t DepthDatasetReader::frames() const { return impl_->frames; }

void DepthDatasetReader::read(std::uint64_t index, float* out) const { read_batch(index, 1, out); }

void DepthDatasetReader::read_mm(std::uint64_t index, std::uint16_t* out) const {
  read_mm_batch(index, 1, out);
}

void DepthDatasetReader::read_batch(std::uint64_t first, std::uint64_t count, float* out) const {
  // Read as uint16 and scaled here: twice as fast as letting HDF5 convert to float. The
  // scratch buffer is bounded by reading in pieces; the chunk cache keeps a chunk that
  // spans two pieces decompressed.
  const Impl& d = *impl_;
  d.check_range(first, count);
  const std::uint64_t piece =
      std::max<std::uint64_t>(1, kReadPieceBytes / (d.frame_px * sizeof(std::uint16_t)));
  // Kept per thread so that single-frame reads do not map and unmap a fresh buffer each time.
  thread_local std::vector<std::uint16_t> mm;
  mm.resize(std::min(count, piece) * d.frame_px);
  const float scale = d.to_normalised;  // a local, so the float stores cannot alias it
  for (std::uint64_t done = 0; done < count;) {
    const std::uint64_t n = std::min(piece, count - done);
    d.read_rows(first + done, n, H5::PredType::NATIVE_UINT16, mm.data());
    float* dst = out + done * d.frame_px;
    for (std::size_t i = 0; i < n * d.frame_px; ++i) dst[i] = mm[i] * scale;
    done += n;
  }
}

void DepthDatasetReader::read_mm_batch(std::uint64_t first, std::uint64_t count,
                                       std::uint16_t* out) const {
  impl_->read_rows(first, count, H5::PredType::NATIVE_UINT16, out);
}

int DepthDatasetReader::level(std::uint64_t index) const {
  impl_->check_range(index, 1);
  return impl_->levels[index];
}

// ---- merge ---------------------------------------------------------------------------

void merge_datasets(const std::vector<std::string>& inputs, const std::string& output) {
  if (inputs.empty()) fail(output, "nothing to merge (no input files)");
  // Every input is opened and checked before the output is created.
  std::vector<std::unique_ptr<DepthDatasetReader>> readers;
  readers.reserve(inputs.size());
  for (const auto& p : inputs) readers.push_back(std::make_unique<DepthDatasetReader>(p));

  const DatasetMeta& first = readers.front()->meta();
  DatasetMeta merged = first;
  merged.worker_count = 0;
  std::set<int> levels;
  for (std::size_t i = 0; i < readers.size(); ++i) {
    const DatasetMeta& m = readers[i]->meta();
    if (m.width != first.width || m.height != first.height) {
      fail(output, "cannot merge '" + inputs[i] + "' (" + dims_text(m.height, m.width) +
                       ") with '" + inputs[0] + "' (" + dims_text(first.height, first.width) +
                       "): image sizes differ");
    }
    if (m.max_range_m != first.max_range_m) {
      fail(output, "cannot merge '" + inputs[i] + "' (max_range_m " +
                       std::to_string(m.max_range_m) + ") with '" + inputs[0] + "' (" +
                       std::to_string(first.max_range_m) + "): their depths normalise differently");
    }
    levels.insert(m.levels.begin(), m.levels.end());
    merged.worker_count += m.worker_count;
  }
  merged.levels.assign(levels.begin(), levels.end());

  DepthDatasetWriter writer(output, merged);
  const std::size_t frame_px = static_cast<std::size_t>(first.width) * first.height;
  std::vector<std::uint16_t> batch(kMergeBatchFrames * frame_px);
  for (const auto& r : readers) {
    for (std::uint64_t f = 0; f < r->frames(); f += kMergeBatchFrames) {
      const std::uint64_t n = std::min(kMergeBatchFrames, r->frames() - f);
      r->read_mm_batch(f, n, batch.data());
      for (std::uint64_t j = 0; j < n; ++j) writer.append_mm(&batch[j * frame_px], r->level(f + j));
    }
  }
  writer.close();
}

}  // namespace navrl::data
