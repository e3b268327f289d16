#include "data/depth_dataset.h"

#include <H5Cpp.h>
#include <gtest/gtest.h>

#include <unistd.h>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iterator>
#include <limits>
#include <thread>
#include <vector>

namespace navrl::data {
namespace {

namespace fs = std::filesystem;

constexpr int kWidth = 128;  // fast preset
constexpr int kHeight = 72;
constexpr std::size_t kPx = static_cast<std::size_t>(kWidth) * kHeight;
constexpr std::uint64_t kFrames = 150;  // 2 full 64-frame chunks and a partial one
constexpr int kChunk = 64;

// A file name unique to this test and process, removed (with its .partial) at scope exit.
class TempFile {
 public:
  explicit TempFile(const std::string& tag) {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    path_ = (fs::path(::testing::TempDir()) / (std::string("navrl_ds_") + info->name() + "_" + tag +
                                               "_" + std::to_string(::getpid()) + ".h5"))
                .string();
    remove();
  }
  ~TempFile() { remove(); }
  const std::string& path() const { return path_; }

 private:
  void remove() {
    std::error_code ec;
    fs::remove(path_, ec);
    fs::remove(path_ + ".partial", ec);
  }
  std::string path_;
};

DatasetMeta test_meta() {
  DatasetMeta m;
  m.width = kWidth;
  m.height = kHeight;
  m.preset = "fast";
  m.seed = 0x123456789abcdef0ULL;  // above 2^63: checks the unsigned type survives
  m.levels = {0, 3, 7};
  m.max_range_m = 10.0;
  m.created_by = "depth_dataset_test";
  m.worker_count = 3;
  return m;
}

// Known, non-smooth content: every frame, row and column distinct, all within 10 m.
std::uint16_t known_mm(std::uint64_t frame, std::size_t r, std::size_t c) {
  return static_cast<std::uint16_t>((frame * 131 + r * 17 + c * 3) % 10001);
}

std::vector<std::uint16_t> known_frame(std::uint64_t frame) {
  std::vector<std::uint16_t> img(kPx);
  for (std::size_t r = 0; r < kHeight; ++r) {
    for (std::size_t c = 0; c < kWidth; ++c) img[r * kWidth + c] = known_mm(frame, r, c);
  }
  return img;
}

int known_level(std::uint64_t frame) { return static_cast<int>(frame % 3 == 0 ? 7 : frame % 4); }

void write_known(const std::string& path, std::uint64_t frames, DatasetMeta meta = test_meta()) {
  DepthDatasetWriter w(path, meta, kChunk);
  for (std::uint64_t f = 0; f < frames; ++f) w.append_mm(known_frame(f).data(), known_level(f));
  EXPECT_EQ(w.frames(), frames);
  w.close();
}

bool contains(const std::string& s, const std::string& part) {
  return s.find(part) != std::string::npos;
}

// The DatasetError message opening `path`, or "" if it opened.
std::string open_error(const std::string& path) {
  try {
    DepthDatasetReader r(path);
  } catch (const DatasetError& e) {
    return e.what();
  }
  return "";
}

TEST(DepthDataset, FrameCountIncludesThePartialLastChunk) {
  TempFile file("a");
  write_known(file.path(), kFrames);
  DepthDatasetReader r(file.path());
  EXPECT_EQ(r.frames(), kFrames);
}

TEST(DepthDataset, MetadataRoundTripsEveryField) {
  TempFile file("a");
  write_known(file.path(), kFrames);
  const DatasetMeta want = test_meta();
  const DatasetMeta got = DepthDatasetReader(file.path()).meta();
  EXPECT_EQ(got.width, want.width);
  EXPECT_EQ(got.height, want.height);
  EXPECT_EQ(got.preset, want.preset);
  EXPECT_EQ(got.seed, want.seed);
  EXPECT_EQ(got.levels, want.levels);
  EXPECT_EQ(got.max_range_m, want.max_range_m);
  EXPECT_EQ(got.created_by, want.created_by);
  EXPECT_EQ(got.worker_count, want.worker_count);
}

TEST(DepthDataset, EmptyStringsAndLevelsRoundTrip) {
  TempFile file("a");
  DatasetMeta meta = test_meta();
  meta.preset.clear();
  meta.created_by.clear();
  meta.levels.clear();
  write_known(file.path(), 1, meta);
  const DatasetMeta got = DepthDatasetReader(file.path()).meta();
  EXPECT_EQ(got.preset, "");
  EXPECT_EQ(got.created_by, "");
  EXPECT_TRUE(got.levels.empty());
}

TEST(DepthDataset, MillimetresRoundTripExactly) {
  TempFile file("a");
  write_known(file.path(), kFrames);
  DepthDatasetReader r(file.path());
  std::vector<std::uint16_t> img(kPx);
  for (std::uint64_t f = 0; f < kFrames; ++f) {
    r.read_mm(f, img.data());
    ASSERT_EQ(img, known_frame(f)) << "frame " << f;
  }
}

TEST(DepthDataset, NormalisedRoundTripIsWithinHalfAMillimetre) {
  // Writing rounds to the nearest mm (error <= 0.5 mm); reading back is exact up to float
  // rounding (~1e-7 relative, i.e. ~1e-3 mm at 10 m), hence the small extra margin.
  TempFile file("a");
  const DatasetMeta meta = test_meta();
  const double mm_per_unit = meta.max_range_m * 1000.0;
  std::vector<std::vector<float>> frames;
  {
    DepthDatasetWriter w(file.path(), meta, kChunk);
    for (std::uint64_t f = 0; f < kFrames; ++f) {
      std::vector<float> img(kPx);
      for (std::size_t i = 0; i < kPx; ++i) {
        img[i] = static_cast<float>(std::fmod(0.000123 * (f * kPx + i) + 0.37 * f, 1.0));
      }
      w.append(img.data(), known_level(f));
      frames.push_back(std::move(img));
    }
  }  // the destructor closes
  DepthDatasetReader r(file.path());
  ASSERT_EQ(r.frames(), kFrames);
  std::vector<float> img(kPx);
  double worst_mm = 0;
  for (std::uint64_t f = 0; f < kFrames; ++f) {
    r.read(f, img.data());
    for (std::size_t i = 0; i < kPx; ++i) {
      worst_mm = std::max(worst_mm, std::abs(double(img[i]) - frames[f][i]) * mm_per_unit);
    }
  }
  EXPECT_LE(worst_mm, 0.5 + 2e-3);
  EXPECT_GT(worst_mm, 0.4);  // the values really were rounded to mm, not stored as floats
}

TEST(DepthDataset, LevelsRoundTrip) {
  TempFile file("a");
  write_known(file.path(), kFrames);
  DepthDatasetReader r(file.path());
  for (std::uint64_t f = 0; f < kFrames; ++f) EXPECT_EQ(r.level(f), known_level(f)) << f;
}

TEST(DepthDataset, ReadBatchEqualsSingleReads) {
  TempFile file("a");
  write_known(file.path(), kFrames);
  DepthDatasetReader r(file.path());
  // Batches inside a chunk, across two chunk boundaries, and up to the last frame.
  for (const auto& [first, count] : std::vector<std::pair<std::uint64_t, std::uint64_t>>{
           {0, 1}, {3, 10}, {50, 90}, {140, 10}, {0, kFrames}}) {
    std::vector<float> batch(count * kPx), single(kPx);
    std::vector<std::uint16_t> batch_mm(count * kPx), single_mm(kPx);
    r.read_batch(first, count, batch.data());
    r.read_mm_batch(first, count, batch_mm.data());
    for (std::uint64_t j = 0; j < count; ++j) {
      r.read(first + j, single.data());
      r.read_mm(first + j, single_mm.data());
      ASSERT_TRUE(std::equal(single.begin(), single.end(), batch.begin() + j * kPx))
          << "frame " << first + j << " of batch at " << first;
      ASSERT_TRUE(std::equal(single_mm.begin(), single_mm.end(), batch_mm.begin() + j * kPx));
    }
  }
}

TEST(DepthDataset, ReadingPastTheEndThrowsOutOfRange) {
  TempFile file("a");
  write_known(file.path(), 10);
  DepthDatasetReader r(file.path());
  std::vector<float> img(2 * kPx);
  EXPECT_THROW(r.read(10, img.data()), std::out_of_range);
  EXPECT_THROW(r.read_batch(9, 2, img.data()), std::out_of_range);
  EXPECT_THROW(r.level(10), std::out_of_range);
  EXPECT_NO_THROW(r.read_batch(10, 0, img.data()));
}

TEST(DepthDataset, ValuesOutsideTheUnitIntervalAreClamped) {
  TempFile file("a");
  DatasetMeta meta = test_meta();
  std::vector<float> img(kPx, 0.5f);
  img[0] = -0.25f;                                   // nearer than min range -> 0 mm
  img[1] = 1.75f;                                    // beyond max range -> 10000 mm
  img[2] = std::numeric_limits<float>::infinity();   // -> 10000 mm
  img[3] = -std::numeric_limits<float>::infinity();  // -> 0 mm
  img[4] = std::numeric_limits<float>::quiet_NaN();  // no valid depth -> 0 mm
  img[5] = 1.0f;                                     // exactly max range
  std::vector<std::uint16_t> mm(kPx, 5000);
  mm[0] = 12000;  // beyond 10 m -> 10000 mm
  {
    DepthDatasetWriter w(file.path(), meta);
    w.append(img.data(), 0);
    w.append_mm(mm.data(), 0);
  }
  DepthDatasetReader r(file.path());
  std::vector<std::uint16_t> got(kPx);
  r.read_mm(0, got.data());
  EXPECT_EQ(got[0], 0);
  EXPECT_EQ(got[1], 10000);
  EXPECT_EQ(got[2], 10000);
  EXPECT_EQ(got[3], 0);
  EXPECT_EQ(got[4], 0);
  EXPECT_EQ(got[5], 10000);
  EXPECT_EQ(got[6], 5000);
  r.read_mm(1, got.data());
  EXPECT_EQ(got[0], 10000);
  std::vector<float> norm(kPx);
  r.read(0, norm.data());
  EXPECT_FLOAT_EQ(norm[1], 1.0f);
  EXPECT_FLOAT_EQ(norm[0], 0.0f);
}

TEST(DepthDataset, RangesBeyondUint16ClampTo65535Millimetres) {
  // 100 m * 1000 = 100000 mm does not fit 16 bits; 65535 is the most the file can hold.
  TempFile file("a");
  DatasetMeta meta = test_meta();
  meta.max_range_m = 100.0;
  std::vector<float> img(kPx, 1.0f);
  img[1] = 0.5f;  // 50000 mm still fits
  {
    DepthDatasetWriter w(file.path(), meta);
    w.append(img.data(), 0);
  }
  std::vector<std::uint16_t> got(kPx);
  DepthDatasetReader(file.path()).read_mm(0, got.data());
  EXPECT_EQ(got[0], 65535);
  EXPECT_EQ(got[1], 50000);
}

TEST(DepthDataset, FileAppearsUnderItsNameOnlyWhenClosed) {
  TempFile file("a");
  DepthDatasetWriter w(file.path(), test_meta(), kChunk);
  for (std::uint64_t f = 0; f < 70; ++f) w.append_mm(known_frame(f).data(), 0);
  EXPECT_FALSE(fs::exists(file.path()));
  EXPECT_TRUE(fs::exists(file.path() + ".partial"));
  w.close();
  EXPECT_TRUE(fs::exists(file.path()));
  EXPECT_FALSE(fs::exists(file.path() + ".partial"));
  EXPECT_THROW(w.append_mm(known_frame(0).data(), 0), std::logic_error);
  w.close();  // idempotent
  EXPECT_EQ(DepthDatasetReader(file.path()).frames(), 70u);
}

TEST(DepthDataset, WriterDestroyedByAnExceptionPublishesNothing) {
  TempFile file("a");
  try {
    DepthDatasetWriter w(file.path(), test_meta(), kChunk);
    for (std::uint64_t f = 0; f < 70; ++f) w.append_mm(known_frame(f).data(), 0);
    throw std::runtime_error("worker failed");
  } catch (const std::runtime_error&) {
  }
  EXPECT_FALSE(fs::exists(file.path()));
  EXPECT_FALSE(fs::exists(file.path() + ".partial"));
}

TEST(DepthDataset, EmptyDatasetHasNoFrames) {
  TempFile file("a");
  DepthDatasetWriter(file.path(), test_meta()).close();
  DepthDatasetReader r(file.path());
  EXPECT_EQ(r.frames(), 0u);
  EXPECT_EQ(r.meta().width, kWidth);
}

TEST(DepthDataset, InvalidWriterArgumentsAreRejected) {
  TempFile file("a");
  DatasetMeta meta = test_meta();
  meta.width = 0;
  EXPECT_THROW(DepthDatasetWriter(file.path(), meta), std::invalid_argument);
  meta = test_meta();
  meta.max_range_m = 0;
  EXPECT_THROW(DepthDatasetWriter(file.path(), meta), std::invalid_argument);
  EXPECT_THROW(DepthDatasetWriter(file.path(), test_meta(), 0), std::invalid_argument);
}

TEST(DepthDataset, UncreatableFileGivesDatasetError) {
  const std::string path = ::testing::TempDir() + "/no_such_dir_navrl/x.h5";
  try {
    DepthDatasetWriter w(path, test_meta());
    FAIL() << "created " << path;
  } catch (const DatasetError& e) {
    EXPECT_TRUE(contains(e.what(), path)) << e.what();
  }
}

TEST(DepthDataset, TruncatedFileGivesDatasetErrorNamingTheFile) {
  TempFile file("a"), cut("cut");
  write_known(file.path(), kFrames);
  fs::copy_file(file.path(), cut.path());
  fs::resize_file(cut.path(), fs::file_size(file.path()) / 2);
  const std::string what = open_error(cut.path());
  EXPECT_TRUE(contains(what, cut.path())) << what;
  EXPECT_TRUE(contains(what, "truncated")) << what;
}

TEST(DepthDataset, NonHdf5FileGivesDatasetError) {
  TempFile file("a");
  std::ofstream(file.path()) << "depth,level\n0.5,1\n";
  const std::string what = open_error(file.path());
  EXPECT_TRUE(contains(what, file.path())) << what;
  EXPECT_TRUE(contains(what, "not an HDF5 file")) << what;
}

TEST(DepthDataset, MissingFileGivesDatasetError) {
  TempFile file("a");
  const std::string what = open_error(file.path());
  EXPECT_TRUE(contains(what, file.path())) << what;
  EXPECT_TRUE(contains(what, "no such file")) << what;
}

// Edits a finished file with plain HDF5, the way a foreign tool or a bug would.
void edit(const std::string& path, const std::function<void(H5::H5File&)>& change) {
  H5::H5File f(path, H5F_ACC_RDWR);
  change(f);
}

void set_string_attr(H5::H5File& f, const char* name, const std::string& value) {
  f.removeAttr(name);
  H5::StrType type(H5::PredType::C_S1, H5T_VARIABLE);
  f.createAttribute(name, type, H5::DataSpace(H5S_SCALAR)).write(type, value);
}

TEST(DepthDataset, OtherFormatIsRejected) {
  TempFile file("a");
  write_known(file.path(), 3);
  edit(file.path(), [](H5::H5File& f) { set_string_attr(f, "format", "navrl-depth-v0"); });
  const std::string what = open_error(file.path());
  EXPECT_TRUE(contains(what, "format is 'navrl-depth-v0', expected 'navrl-depth-v1'")) << what;
}

TEST(DepthDataset, MissingFormatIsRejected) {
  TempFile file("a");
  write_known(file.path(), 3);
  edit(file.path(), [](H5::H5File& f) { f.removeAttr("format"); });
  EXPECT_TRUE(contains(open_error(file.path()), "no 'format' attribute"));
}

TEST(DepthDataset, LevelLengthDifferentFromFrameCountIsRejected) {
  TempFile file("a");
  write_known(file.path(), kFrames);
  edit(file.path(), [](H5::H5File& f) {
    const hsize_t shorter[1] = {kFrames - 1};
    f.openDataSet("level").extend(shorter);
  });
  const std::string what = open_error(file.path());
  EXPECT_TRUE(contains(what, "/level has 149 entries but /depth_mm has 150 frames")) << what;
}

TEST(DepthDataset, MissingDatasetOrAttributeIsRejected) {
  TempFile a("a"), b("b");
  write_known(a.path(), 3);
  write_known(b.path(), 3);
  edit(a.path(), [](H5::H5File& f) { f.unlink("depth_mm"); });
  edit(b.path(), [](H5::H5File& f) { f.removeAttr("seed"); });
  EXPECT_TRUE(contains(open_error(a.path()), "missing dataset /depth_mm"));
  EXPECT_TRUE(contains(open_error(b.path()), "missing root attribute 'seed'"));
}

TEST(DepthDataset, WrongShapeOrTypeIsRejected) {
  TempFile shape("shape"), type("type"), attr("attr");
  write_known(shape.path(), 3);
  write_known(type.path(), 3);
  write_known(attr.path(), 3);
  edit(shape.path(), [](H5::H5File& f) {
    f.removeAttr("width");
    const std::int32_t w = 64;
    f.createAttribute("width", H5::PredType::STD_I32LE, H5::DataSpace(H5S_SCALAR))
        .write(H5::PredType::NATIVE_INT32, &w);
  });
  edit(type.path(), [](H5::H5File& f) {
    f.unlink("level");
    const hsize_t n[1] = {3};
    f.createDataSet("level", H5::PredType::IEEE_F32LE, H5::DataSpace(1, n));
  });
  edit(attr.path(), [](H5::H5File& f) { set_string_attr(f, "max_range_m", "10 m"); });
  EXPECT_TRUE(contains(open_error(shape.path()), "frames are 128x72 but the attributes say 64x72"))
      << open_error(shape.path());
  EXPECT_TRUE(contains(open_error(type.path()), "/level is not int32"));
  EXPECT_TRUE(contains(open_error(attr.path()), "'max_range_m' is of type string, expected float"));
}

TEST(DepthDataset, FileLayoutIsTheDocumentedOne) {
  // What other tools (h5py, h5dump) see: the layout in depth_dataset.h.
  TempFile file("a");
  write_known(file.path(), kFrames);
  H5::H5File f(file.path(), H5F_ACC_RDONLY);
  const H5::DataSet depth = f.openDataSet("depth_mm");
  EXPECT_TRUE(depth.getDataType() == H5::PredType::STD_U16LE);
  hsize_t dims[3], max_dims[3], chunk[3];
  ASSERT_EQ(depth.getSpace().getSimpleExtentDims(dims, max_dims), 3);
  EXPECT_EQ(dims[0], kFrames);
  EXPECT_EQ(dims[1], hsize_t{kHeight});
  EXPECT_EQ(dims[2], hsize_t{kWidth});
  EXPECT_EQ(max_dims[0], H5S_UNLIMITED);
  const H5::DSetCreatPropList props = depth.getCreatePlist();
  ASSERT_EQ(props.getLayout(), H5D_CHUNKED);
  props.getChunk(3, chunk);
  EXPECT_EQ(chunk[0], hsize_t{kChunk});
  EXPECT_EQ(chunk[1], hsize_t{kHeight});
  EXPECT_EQ(chunk[2], hsize_t{kWidth});
  ASSERT_EQ(props.getNfilters(), 2);
  unsigned flags = 0, level = 0;
  std::size_t n_values = 1;
  char name[32];
  unsigned config = 0;
  EXPECT_EQ(props.getFilter(0, flags, n_values, &level, sizeof name, name, config),
            H5Z_FILTER_SHUFFLE);
  n_values = 1;
  EXPECT_EQ(props.getFilter(1, flags, n_values, &level, sizeof name, name, config),
            H5Z_FILTER_DEFLATE);
  EXPECT_EQ(level, 4u);
  const H5::DataSet levels = f.openDataSet("level");
  EXPECT_TRUE(levels.getDataType() == H5::PredType::STD_I32LE);
  std::string format;
  const H5::Attribute a = f.openAttribute("format");
  a.read(a.getStrType(), format);
  EXPECT_EQ(format, "navrl-depth-v1");
}

TEST(DepthDataset, MergeConcatenatesFramesLevelsAndMetadata) {
  TempFile a("a"), b("b"), out("out");
  DatasetMeta meta_b = test_meta();
  meta_b.levels = {1, 3};
  meta_b.worker_count = 2;
  write_known(a.path(), kFrames);
  {
    DepthDatasetWriter w(b.path(), meta_b, kChunk);
    for (std::uint64_t f = 0; f < 20; ++f) w.append_mm(known_frame(1000 + f).data(), 9);
  }
  merge_datasets({a.path(), b.path()}, out.path());

  DepthDatasetReader r(out.path());
  ASSERT_EQ(r.frames(), kFrames + 20);
  EXPECT_EQ(r.meta().levels, (std::vector<int>{0, 1, 3, 7}));  // sorted union
  EXPECT_EQ(r.meta().worker_count, 5u);                        // 3 + 2
  EXPECT_EQ(r.meta().seed, test_meta().seed);
  EXPECT_EQ(r.meta().preset, "fast");
  std::vector<std::uint16_t> img(kPx);
  for (std::uint64_t f = 0; f < r.frames(); ++f) {
    const bool from_a = f < kFrames;
    r.read_mm(f, img.data());
    ASSERT_EQ(img, known_frame(from_a ? f : 1000 + f - kFrames)) << "frame " << f;
    ASSERT_EQ(r.level(f), from_a ? known_level(f) : 9) << "frame " << f;
  }
}

// Provenance quotes a dataset's sha256, so writing the same frames again must give the same
// bytes: no creation times (HDF5 stores them by default, at one-second resolution).
TEST(DepthDataset, SameFramesGiveTheSameBytes) {
  TempFile a("a"), b("b"), c("c"), merged_ab("mab"), merged_cb("mcb");
  write_known(a.path(), kFrames);
  std::this_thread::sleep_for(std::chrono::milliseconds(1100));
  write_known(b.path(), kFrames);
  write_known(c.path(), kFrames);
  const auto bytes = [](const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    return std::vector<char>(std::istreambuf_iterator<char>(in), {});
  };
  ASSERT_FALSE(bytes(a.path()).empty());
  EXPECT_EQ(bytes(a.path()), bytes(b.path()));
  merge_datasets({a.path(), b.path()}, merged_ab.path());
  std::this_thread::sleep_for(std::chrono::milliseconds(1100));
  merge_datasets({c.path(), b.path()}, merged_cb.path());
  EXPECT_EQ(bytes(merged_ab.path()), bytes(merged_cb.path()));
}

TEST(DepthDataset, MergeRejectsMismatchedSizes) {
  TempFile a("a"), b("b"), out("out");
  write_known(a.path(), 5);
  DatasetMeta thesis = test_meta();
  thesis.width = 480;
  thesis.height = 270;
  {
    DepthDatasetWriter w(b.path(), thesis);
    std::vector<std::uint16_t> img(480 * 270, 1000);
    w.append_mm(img.data(), 0);
  }
  try {
    merge_datasets({a.path(), b.path()}, out.path());
    FAIL() << "merged 128x72 with 480x270";
  } catch (const DatasetError& e) {
    EXPECT_TRUE(contains(e.what(), "image sizes differ")) << e.what();
    EXPECT_TRUE(contains(e.what(), b.path())) << e.what();
  }
  EXPECT_FALSE(fs::exists(out.path()));
}

TEST(DepthDataset, SmoothImagesCompressWell) {
  // A tilted floor plane plus a wall: depth varies by a few mm per pixel, which is what most
  // of a depth image looks like. Raw size is 150 * 72 * 128 * 2 B = 2.76 MB.
  TempFile file("a");
  {
    DepthDatasetWriter w(file.path(), test_meta(), kChunk);
    std::vector<float> img(kPx);
    for (std::uint64_t f = 0; f < kFrames; ++f) {
      for (std::size_t r = 0; r < kHeight; ++r) {
        for (std::size_t c = 0; c < kWidth; ++c) {
          const double floor = 0.9 - 0.008 * r + 0.0005 * c + 0.001 * f;
          img[r * kWidth + c] = static_cast<float>(c > 80 ? 0.3 + 0.001 * f : floor);
        }
      }
      w.append(img.data(), 0);
    }
  }
  const double raw = double(kFrames) * kPx * sizeof(std::uint16_t);
  const double ratio = raw / fs::file_size(file.path());
  EXPECT_GT(ratio, 5.0) << "raw " << raw << " B, file " << fs::file_size(file.path()) << " B";
}

}  // namespace
}  // namespace navrl::data
