#pragma once
// NumPy .npy files (format version 1.0, little-endian float64, C order):
// what np.load reads without any taskgeo code.
#include <cstdint>
#include <string>
#include <vector>

namespace taskgeo {

struct NpyArray {
  std::vector<int64_t> shape;
  std::vector<double> data;  // C order; size = product of shape
};

// The header of a .npy file of this shape: followed by the product of shape
// doubles (little-endian, C order), it is the file EncodeNpy writes.
std::string NpyHeader(const std::vector<int64_t>& shape);
// Serialises to the bytes of a .npy file.
std::string EncodeNpy(const NpyArray& array);
// Parses .npy bytes; accepts '<f8' arrays in C order only.
NpyArray DecodeNpy(const std::string& bytes, const std::string& what);

void WriteNpy(const std::string& path, const NpyArray& array);  // atomic
NpyArray ReadNpy(const std::string& path);

}  // namespace taskgeo
