#include "util/sections.h"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>

#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>

#include "util/hash.h"

namespace navrl {
namespace {
constexpr char kMagic[8] = {'N', 'A', 'V', 'R', 'L', 'S', 'E', 'C'};
constexpr std::uint32_t kVersion = 1;

template <class T>
void put(std::vector<std::uint8_t>& out, T v) {
  const auto* p = reinterpret_cast<const std::uint8_t*>(&v);
  out.insert(out.end(), p, p + sizeof(T));
}
}  // namespace

std::vector<std::uint8_t> pack_sections(const Sections& sections) {
  std::vector<std::uint8_t> out(kMagic, kMagic + 8);
  put<std::uint32_t>(out, kVersion);
  put<std::uint32_t>(out, static_cast<std::uint32_t>(sections.size()));
  for (const auto& [name, bytes] : sections) {
    put<std::uint32_t>(out, static_cast<std::uint32_t>(name.size()));
    out.insert(out.end(), name.begin(), name.end());
    put<std::uint64_t>(out, bytes.size());
    put<std::uint32_t>(out, crc32_update(0, bytes.data(), bytes.size()));
    out.insert(out.end(), bytes.begin(), bytes.end());
  }
  return out;
}

Sections unpack_sections(const std::vector<std::uint8_t>& bytes, const std::string& what) {
  std::size_t at = 0;
  auto need = [&](std::size_t n, const std::string& part) {
    if (bytes.size() - at < n) {
      throw SectionsError(what + ": truncated at " + part + " (" + std::to_string(bytes.size()) +
                          " bytes)");
    }
  };
  auto get32 = [&](const std::string& part) {
    need(4, part);
    std::uint32_t v;
    std::memcpy(&v, bytes.data() + at, 4);
    at += 4;
    return v;
  };
  need(16, "the header");
  if (std::memcmp(bytes.data(), kMagic, 8) != 0) {
    throw SectionsError(what + ": not a navrl sections file (bad magic)");
  }
  at = 8;
  const std::uint32_t version = get32("the version");
  if (version != kVersion) {
    throw SectionsError(what + ": format version " + std::to_string(version) + ", expected " +
                        std::to_string(kVersion));
  }
  const std::uint32_t count = get32("the section count");
  Sections out;
  for (std::uint32_t i = 0; i < count; ++i) {
    const std::uint32_t name_len = get32("a section name");
    need(name_len, "a section name");
    const std::string name(bytes.begin() + static_cast<long>(at),
                           bytes.begin() + static_cast<long>(at + name_len));
    at += name_len;
    need(12, "section '" + name + "'");
    std::uint64_t size;
    std::memcpy(&size, bytes.data() + at, 8);
    at += 8;
    const std::uint32_t crc = get32("section '" + name + "'");
    need(size, "section '" + name + "'");
    std::vector<std::uint8_t> data(bytes.begin() + static_cast<long>(at),
                                   bytes.begin() + static_cast<long>(at + size));
    at += size;
    if (crc32_update(0, data.data(), data.size()) != crc) {
      throw SectionsError(what + ": section '" + name + "' is corrupt (CRC mismatch)");
    }
    out.emplace(name, std::move(data));
  }
  return out;
}

const std::vector<std::uint8_t>& section(const Sections& s, const std::string& name,
                                         const std::string& what) {
  const auto it = s.find(name);
  if (it == s.end()) throw SectionsError(what + ": has no section '" + name + "'");
  return it->second;
}

std::vector<std::uint8_t> to_bytes(const std::string& text) {
  return std::vector<std::uint8_t>(text.begin(), text.end());
}

std::string to_text(const std::vector<std::uint8_t>& bytes) {
  return std::string(bytes.begin(), bytes.end());
}

void write_file_atomic(const std::string& path, const std::vector<std::uint8_t>& bytes) {
  namespace fs = std::filesystem;
  const fs::path p(path);
  if (p.has_parent_path()) fs::create_directories(p.parent_path());
  const std::string tmp = p.string() + ".tmp";
  const int fd = open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) throw std::runtime_error("cannot write '" + tmp + "': " + std::strerror(errno));
  std::size_t done = 0;
  while (done < bytes.size()) {
    const ssize_t n = write(fd, bytes.data() + done, bytes.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) {
      const int err = errno;
      close(fd);
      throw std::runtime_error("cannot write '" + tmp + "': " + std::strerror(err));
    }
    done += static_cast<std::size_t>(n);
  }
  // On disk before the rename, so a crash leaves the old file or the new one, never a torn one.
  if (fsync(fd) != 0 || close(fd) != 0) {
    throw std::runtime_error("cannot flush '" + tmp + "': " + std::strerror(errno));
  }
  fs::rename(tmp, p);
  const std::string dir = p.has_parent_path() ? p.parent_path().string() : ".";
  if (const int dfd = open(dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC); dfd >= 0) {
    fsync(dfd);
    close(dfd);
  }
}

std::vector<std::uint8_t> read_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error("cannot read '" + path + "' (missing or unreadable)");
  return std::vector<std::uint8_t>(std::istreambuf_iterator<char>(in), {});
}

}  // namespace navrl
