#include "util/npz.h"

#include <gtest/gtest.h>

#include <cstdio>
#include <fstream>

#include "util/sections.h"

namespace navrl::util {
namespace {

std::string temp_path(const std::string& name) { return ::testing::TempDir() + "/" + name; }

TEST(Npz, RoundTripKeepsNamesShapesAndValues) {
  const std::string path = temp_path("roundtrip.npz");
  write_npz(path, {{"a", {2, 3}, {1, 2, 3, 4, 5, 6}}, {"b", {3}, {-1.5f, 0, 1e-7f}}});
  const std::vector<NpyArray> back = read_npz(path);
  ASSERT_EQ(back.size(), 2u);
  EXPECT_EQ(back[0].name, "a");
  EXPECT_EQ(back[0].shape, (std::vector<std::int64_t>{2, 3}));
  EXPECT_EQ(back[0].values, (std::vector<float>{1, 2, 3, 4, 5, 6}));
  EXPECT_EQ(back[1].name, "b");
  EXPECT_EQ(back[1].shape, (std::vector<std::int64_t>{3}));
  EXPECT_EQ(back[1].values, (std::vector<float>{-1.5f, 0, 1e-7f}));
}

// numpy aligns the array data to 64 bytes and spells a 1-d shape "(3,)": np.save of a
// float32 [1, 2, 3] (numpy 1.24) is 128 bytes of header, then the 12 data bytes.
TEST(Npz, NpyHeaderIsWhatNumpyWrites) {
  const std::vector<std::uint8_t> b = npy_bytes({"x", {3}, {1, 2, 3}});
  ASSERT_EQ(b.size(), 128u + 12u);
  const std::string header(b.begin() + 10, b.begin() + 128);
  EXPECT_NE(header.find("{'descr': '<f4', 'fortran_order': False, 'shape': (3,), }"),
            std::string::npos);
  EXPECT_EQ(header.back(), '\n');
}

TEST(Npz, ShapeAndValueCountMismatchIsRefused) {
  EXPECT_THROW(npy_bytes({"x", {2, 2}, {1, 2, 3}}), std::runtime_error);
}

TEST(Npz, TruncatedFileIsRefusedWithItsPath) {
  const std::string path = temp_path("truncated.npz");
  write_npz(path, {{"a", {100}, std::vector<float>(100, 1.0f)}});
  std::vector<std::uint8_t> bytes = read_file(path);
  bytes.resize(bytes.size() / 2);
  write_file_atomic(path, bytes);
  try {
    read_npz(path);
    FAIL() << "a truncated npz was read";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find(path), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("truncated"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace navrl::util
