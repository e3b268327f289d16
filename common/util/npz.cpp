#include "util/npz.h"

#include <cstring>
#include <stdexcept>

#include "util/hash.h"
#include "util/sections.h"

namespace navrl::util {
namespace {

// Zip (PKWARE APPNOTE 4.3): local file header, data, ..., central directory, end record.
// Stored (method 0) entries; DOS date 1980-01-01 so the bytes depend on the arrays only.
constexpr std::uint32_t kLocalHeader = 0x04034b50, kCentralHeader = 0x02014b50,
                        kEndRecord = 0x06054b50;
constexpr std::uint16_t kZipVersion = 20, kDosDate = 0x21;

void put16(std::vector<std::uint8_t>& b, std::uint16_t v) {
  b.push_back(static_cast<std::uint8_t>(v));
  b.push_back(static_cast<std::uint8_t>(v >> 8));
}
void put32(std::vector<std::uint8_t>& b, std::uint32_t v) {
  put16(b, static_cast<std::uint16_t>(v));
  put16(b, static_cast<std::uint16_t>(v >> 16));
}
std::uint16_t get16(const std::vector<std::uint8_t>& b, std::size_t at) {
  return static_cast<std::uint16_t>(b.at(at) | b.at(at + 1) << 8);
}
std::uint32_t get32(const std::vector<std::uint8_t>& b, std::size_t at) {
  return get16(b, at) | static_cast<std::uint32_t>(get16(b, at + 2)) << 16;
}

// A Python tuple literal: "(3, 4)", "(3,)", "()".
std::string shape_text(const std::vector<std::int64_t>& shape) {
  std::string s = "(";
  for (std::size_t i = 0; i < shape.size(); ++i) s += (i ? ", " : "") + std::to_string(shape[i]);
  return s + (shape.size() == 1 ? ",)" : ")");
}

}  // namespace

std::vector<std::uint8_t> npy_bytes(const NpyArray& a) {
  std::int64_t n = 1;
  for (std::int64_t d : a.shape) n *= d;
  if (n != static_cast<std::int64_t>(a.values.size())) {
    throw std::runtime_error("npy array '" + a.name + "': " + std::to_string(a.values.size()) +
                             " values for shape " + shape_text(a.shape));
  }
  // Header: magic, version 1.0, uint16 length, a Python dict literal padded with spaces and
  // ending in '\n' so that data starts at a multiple of 64 bytes (numpy's alignment).
  std::string header =
      "{'descr': '<f4', 'fortran_order': False, 'shape': " + shape_text(a.shape) + ", }";
  const std::size_t preamble = 10;
  while ((preamble + header.size() + 1) % 64 != 0) header += ' ';
  header += '\n';
  std::vector<std::uint8_t> b = {0x93, 'N', 'U', 'M', 'P', 'Y', 1, 0};
  put16(b, static_cast<std::uint16_t>(header.size()));
  b.insert(b.end(), header.begin(), header.end());
  const auto* p = reinterpret_cast<const std::uint8_t*>(a.values.data());
  b.insert(b.end(), p, p + a.values.size() * sizeof(float));
  return b;
}

void write_npz(const std::string& path, const std::vector<NpyArray>& arrays) {
  std::vector<std::uint8_t> zip, central;
  for (const NpyArray& a : arrays) {
    const std::vector<std::uint8_t> data = npy_bytes(a);
    const std::string name = a.name + ".npy";
    const std::uint32_t crc = crc32_update(0, data.data(), data.size());
    const auto size = static_cast<std::uint32_t>(data.size());
    if (data.size() >= 0xffffffffu) throw std::runtime_error("npz '" + path + "': array too large");
    const auto offset = static_cast<std::uint32_t>(zip.size());
    for (std::vector<std::uint8_t>* h : {&zip, &central}) {
      const bool local = h == &zip;
      put32(*h, local ? kLocalHeader : kCentralHeader);
      if (!local) put16(*h, kZipVersion);  // version made by
      put16(*h, kZipVersion);              // version needed
      put16(*h, 0);                        // flags
      put16(*h, 0);                        // method: stored
      put16(*h, 0);                        // time
      put16(*h, kDosDate);
      put32(*h, crc);
      put32(*h, size);  // compressed
      put32(*h, size);  // uncompressed
      put16(*h, static_cast<std::uint16_t>(name.size()));
      put16(*h, 0);  // extra
      if (!local) {
        put16(*h, 0);  // comment
        put16(*h, 0);  // disk
        put16(*h, 0);  // internal attributes
        put32(*h, 0);  // external attributes
        put32(*h, offset);
      }
      h->insert(h->end(), name.begin(), name.end());
    }
    zip.insert(zip.end(), data.begin(), data.end());
  }
  const auto central_offset = static_cast<std::uint32_t>(zip.size());
  zip.insert(zip.end(), central.begin(), central.end());
  put32(zip, kEndRecord);
  put16(zip, 0);
  put16(zip, 0);
  put16(zip, static_cast<std::uint16_t>(arrays.size()));
  put16(zip, static_cast<std::uint16_t>(arrays.size()));
  put32(zip, static_cast<std::uint32_t>(central.size()));
  put32(zip, central_offset);
  put16(zip, 0);
  write_file_atomic(path, zip);
}

std::vector<NpyArray> read_npz(const std::string& path) {
  const std::vector<std::uint8_t> zip = read_file(path);
  const auto fail = [&](const std::string& what) {
    return std::runtime_error("npz '" + path + "': " + what);
  };
  std::vector<NpyArray> arrays;
  std::size_t at = 0;
  try {
    while (at + 4 <= zip.size() && get32(zip, at) == kLocalHeader) {
      if (get16(zip, at + 8) != 0) throw fail("compressed entries are not supported");
      const std::uint32_t size = get32(zip, at + 18);
      const std::uint16_t name_len = get16(zip, at + 26), extra_len = get16(zip, at + 28);
      std::string name(zip.begin() + static_cast<std::ptrdiff_t>(at + 30),
                       zip.begin() + static_cast<std::ptrdiff_t>(at + 30 + name_len));
      const std::size_t data = at + 30 + name_len + extra_len;
      if (data + size > zip.size()) throw fail("entry '" + name + "' is truncated");
      if (name.size() < 4 || name.substr(name.size() - 4) != ".npy" ||
          std::memcmp(&zip[data], "\x93NUMPY", 6) != 0) {
        throw fail("entry '" + name + "' is not a .npy array");
      }
      const std::uint16_t header_len = get16(zip, data + 8);
      const std::string header(zip.begin() + static_cast<std::ptrdiff_t>(data + 10),
                               zip.begin() + static_cast<std::ptrdiff_t>(data + 10 + header_len));
      if (header.find("'<f4'") == std::string::npos ||
          header.find("'fortran_order': False") == std::string::npos) {
        throw fail("entry '" + name + "' is not a C-order little-endian float32 array");
      }
      NpyArray a;
      a.name = name.substr(0, name.size() - 4);
      const std::size_t open = header.find("'shape': (") + 10, close = header.find(')', open);
      std::string dims = header.substr(open, close - open);
      std::size_t pos = 0;
      while (pos < dims.size()) {
        const std::size_t comma = dims.find(',', pos);
        const std::string d = dims.substr(pos, comma == std::string::npos ? comma : comma - pos);
        if (d.find_first_not_of(' ') != std::string::npos) a.shape.push_back(std::stoll(d));
        if (comma == std::string::npos) break;
        pos = comma + 1;
      }
      const std::size_t payload = data + 10 + header_len, bytes = data + size - payload;
      a.values.resize(bytes / sizeof(float));
      std::memcpy(a.values.data(), &zip[payload], a.values.size() * sizeof(float));
      arrays.push_back(std::move(a));
      at = data + size;
    }
  } catch (const std::out_of_range&) {
    throw fail("truncated");
  }
  if (arrays.empty()) throw fail("no arrays (not an npz file?)");
  return arrays;
}

}  // namespace navrl::util
