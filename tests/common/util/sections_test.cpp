#include "util/sections.h"

#include <gtest/gtest.h>

#include <filesystem>

namespace navrl {
namespace {

TEST(Sections, RoundTripAndClearErrors) {
  const Sections s = {{"a", {1, 2, 3}}, {"empty", {}}, {"text", to_bytes("hello")}};
  const std::vector<std::uint8_t> bytes = pack_sections(s);
  EXPECT_EQ(unpack_sections(bytes, "x"), s);
  EXPECT_EQ(to_text(section(s, "text", "x")), "hello");
  try {
    section(s, "missing", "ck.bin");
    FAIL();
  } catch (const SectionsError& e) {
    EXPECT_NE(std::string(e.what()).find("ck.bin: has no section 'missing'"), std::string::npos);
  }

  std::vector<std::uint8_t> cut(bytes.begin(), bytes.end() - 2);
  try {
    unpack_sections(cut, "f");
    FAIL();
  } catch (const SectionsError& e) {
    EXPECT_NE(std::string(e.what()).find("truncated"), std::string::npos) << e.what();
  }
  std::vector<std::uint8_t> flipped = bytes;
  flipped.back() ^= 1;  // last byte of section "text"
  try {
    unpack_sections(flipped, "f");
    FAIL();
  } catch (const SectionsError& e) {
    EXPECT_NE(std::string(e.what()).find("section 'text' is corrupt"), std::string::npos);
  }
  EXPECT_THROW(unpack_sections(to_bytes("not a sections file at all"), "f"), SectionsError);
}

TEST(Sections, AtomicFileWriteAndRead) {
  const std::string dir = ::testing::TempDir() + "/sections_test";
  const std::string path = dir + "/sub/file.bin";
  write_file_atomic(path, {9, 8, 7});
  EXPECT_EQ(read_file(path), (std::vector<std::uint8_t>{9, 8, 7}));
  EXPECT_FALSE(std::filesystem::exists(path + ".tmp"));
  EXPECT_THROW(read_file(dir + "/nope.bin"), std::runtime_error);
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace navrl
