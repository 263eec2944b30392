#include "taskgeo/core/npy.h"

#include <cstring>
#include <numeric>

#include "taskgeo/core/error.h"
#include "taskgeo/core/files.h"

namespace taskgeo {
namespace {

int64_t Product(const std::vector<int64_t>& shape) {
  return std::accumulate(shape.begin(), shape.end(), int64_t{1}, std::multiplies<int64_t>());
}

}  // namespace

std::string NpyHeader(const std::vector<int64_t>& dims) {
  std::string shape = "(";
  for (size_t i = 0; i < dims.size(); ++i) {
    shape += std::to_string(dims[i]);
    if (dims.size() == 1 || i + 1 < dims.size()) shape += ",";
    if (i + 1 < dims.size()) shape += " ";
  }
  shape += ")";
  std::string header = "{'descr': '<f8', 'fortran_order': False, 'shape': " + shape + ", }";
  // Magic (6) + version (2) + header length (2) + header, padded with spaces
  // and a newline to a multiple of 64 bytes, as the format requires.
  const size_t unpadded = 10 + header.size() + 1;
  header.append((64 - unpadded % 64) % 64, ' ');
  header += '\n';
  std::string out = "\x93NUMPY";
  out += '\x01';
  out += '\x00';
  const uint16_t len = static_cast<uint16_t>(header.size());
  out += static_cast<char>(len & 0xff);
  out += static_cast<char>(len >> 8);
  out += header;
  return out;
}

std::string EncodeNpy(const NpyArray& array) {
  Require(Product(array.shape) == static_cast<int64_t>(array.data.size()), "npy: data size does not match shape");
  std::string out = NpyHeader(array.shape);
  const size_t offset = out.size();
  out.resize(offset + array.data.size() * sizeof(double));
  std::memcpy(&out[offset], array.data.data(), array.data.size() * sizeof(double));
  return out;
}

NpyArray DecodeNpy(const std::string& bytes, const std::string& what) {
  Require(bytes.size() >= 10 && bytes.compare(0, 6, "\x93NUMPY") == 0, what + ": not a .npy file");
  const int major = static_cast<unsigned char>(bytes[6]);
  size_t header_len = 0, offset = 0;
  if (major == 1) {
    header_len = static_cast<unsigned char>(bytes[8]) | (static_cast<unsigned char>(bytes[9]) << 8);
    offset = 10;
  } else {
    Require(bytes.size() >= 12, what + ": truncated .npy header");
    header_len = 0;
    for (int i = 0; i < 4; ++i) header_len |= static_cast<size_t>(static_cast<unsigned char>(bytes[8 + i])) << (8 * i);
    offset = 12;
  }
  Require(bytes.size() >= offset + header_len, what + ": truncated .npy header");
  const std::string header = bytes.substr(offset, header_len);
  Require(header.find("'<f8'") != std::string::npos, what + ": only float64 ('<f8') arrays are supported");
  Require(header.find("'fortran_order': False") != std::string::npos, what + ": only C-order arrays are supported");
  const size_t open = header.find('(', header.find("'shape'"));
  const size_t close = header.find(')', open);
  Require(open != std::string::npos && close != std::string::npos, what + ": malformed .npy shape");
  NpyArray array;
  std::string dims = header.substr(open + 1, close - open - 1);
  size_t pos = 0;
  while (pos < dims.size()) {
    const size_t comma = dims.find(',', pos);
    const std::string item = dims.substr(pos, comma == std::string::npos ? std::string::npos : comma - pos);
    const size_t first = item.find_first_not_of(' ');
    if (first != std::string::npos) {
      const size_t last = item.find_last_not_of(' ');
      const std::string digits = item.substr(first, last - first + 1);
      Require(digits.size() <= 18 && digits.find_first_not_of("0123456789") == std::string::npos,
              what + ": malformed .npy shape '" + dims + "'");
      array.shape.push_back(std::stoll(digits));
    }
    if (comma == std::string::npos) break;
    pos = comma + 1;
  }
  // The data must fill the file exactly: compare element counts, which
  // cannot overflow, before any product of the shape is formed.
  const size_t data_offset = offset + header_len;
  const size_t available = (bytes.size() - data_offset) / sizeof(double);
  int64_t n = 1;
  for (const int64_t d : array.shape) {
    Require(d == 0 || n <= static_cast<int64_t>(available) / d, what + ": data size does not match the .npy shape");
    n *= d;
  }
  Require(bytes.size() == data_offset + static_cast<size_t>(n) * sizeof(double),
          what + ": data size does not match the .npy shape");
  array.data.resize(static_cast<size_t>(n));
  std::memcpy(array.data.data(), bytes.data() + data_offset, static_cast<size_t>(n) * sizeof(double));
  return array;
}

void WriteNpy(const std::string& path, const NpyArray& array) { WriteFileAtomically(path, EncodeNpy(array)); }

NpyArray ReadNpy(const std::string& path) { return DecodeNpy(ReadFile(path), path); }

}  // namespace taskgeo
