#pragma once
// NumPy .npz files (an uncompressed zip of .npy arrays, format version 1.0) of little-endian
// fp32 arrays, readable by numpy.load. For data that Python users read beside navrl's
// exports (e.g. navrl export's samples.npz).

#include <cstdint>
#include <string>
#include <vector>

namespace navrl::util {

struct NpyArray {
  std::string name;                 // without ".npy"
  std::vector<std::int64_t> shape;  // row-major (C order)
  std::vector<float> values;        // product(shape) values
};

// The bytes of one .npy file.
std::vector<std::uint8_t> npy_bytes(const NpyArray& a);
// Writes `path` atomically; throws std::runtime_error naming the path or the bad array.
void write_npz(const std::string& path, const std::vector<NpyArray>& arrays);
// Reads back what write_npz writes (stored entries of '<f4' C-order arrays only); throws
// std::runtime_error naming the path and what is not understood.
std::vector<NpyArray> read_npz(const std::string& path);

}  // namespace navrl::util
