#pragma once
// A named-sections byte container: "NAVRLSEC" v1, then per section [u32 name length][name]
// [u64 size][u32 CRC-32][bytes]. Checkpoints nest several blobs (networks, optimisers,
// counters) in one file this way; unpack() refuses truncated or corrupt input with a message
// naming the section.

#include <cstdint>
#include <map>
#include <stdexcept>
#include <string>
#include <vector>

namespace navrl {

using Sections = std::map<std::string, std::vector<std::uint8_t>>;

class SectionsError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

std::vector<std::uint8_t> pack_sections(const Sections& sections);
// `what` names the input in error messages (e.g. a file name).
Sections unpack_sections(const std::vector<std::uint8_t>& bytes, const std::string& what);
// The section `name`, or SectionsError naming `what` and the missing section.
const std::vector<std::uint8_t>& section(const Sections& s, const std::string& name,
                                         const std::string& what);

std::vector<std::uint8_t> to_bytes(const std::string& text);
std::string to_text(const std::vector<std::uint8_t>& bytes);

// Whole-file helpers: write to a temporary file and rename, so a crash never leaves a torn
// file in place of the last good one; read throws std::runtime_error naming the path.
void write_file_atomic(const std::string& path, const std::vector<std::uint8_t>& bytes);
std::vector<std::uint8_t> read_file(const std::string& path);

}  // namespace navrl
