#include "taskgeo/core/parse.h"

#include <cmath>
#include <cstdio>
#include <cstdlib>

#include "taskgeo/core/error.h"

namespace taskgeo {

std::string FormatNumber(double value) {
  char text[32];
  for (int digits = 1; digits <= 17; ++digits) {
    std::snprintf(text, sizeof text, "%.*g", digits, value);
    if (std::strtod(text, nullptr) == value) break;
  }
  return text;
}

std::string FormatVector(const Eigen::VectorXd& v, int precision, const std::string& separator) {
  std::string out;
  char text[40];
  for (Eigen::Index i = 0; i < v.size(); ++i) {
    if (i) out += separator;
    if (precision > 0) {
      std::snprintf(text, sizeof text, "%.*g", precision, v[i]);
      out += text;
    } else {
      out += FormatNumber(v[i]);
    }
  }
  return out;
}

double ParseFinite(const std::string& text, const std::string& what) {
  const char* begin = text.c_str();
  char* end = nullptr;
  const double value = std::strtod(begin, &end);
  Require(end != begin && *end == '\0', what + ": '" + text + "' is not a number");
  Require(std::isfinite(value), what + ": '" + text + "' is not finite");
  return value;
}

std::vector<double> ParseVector(const std::string& text, const std::string& what, size_t expected_size) {
  std::vector<double> values;
  size_t pos = 0;
  while (true) {
    const size_t comma = text.find(',', pos);
    values.push_back(ParseFinite(text.substr(pos, comma == std::string::npos ? std::string::npos : comma - pos), what));
    if (comma == std::string::npos) break;
    pos = comma + 1;
  }
  if (expected_size != 0)
    Require(values.size() == expected_size,
            what + ": expected " + std::to_string(expected_size) + " comma-separated numbers, got '" + text + "'");
  return values;
}

std::pair<double, double> ParseRange(const std::string& text, const std::string& what) {
  const size_t colon = text.find(':');
  Require(colon != std::string::npos, what + ": expected lo:hi, got '" + text + "'");
  const double lo = ParseFinite(text.substr(0, colon), what);
  const double hi = ParseFinite(text.substr(colon + 1), what);
  Require(lo < hi, what + ": expected lo < hi, got '" + text + "'");
  return {lo, hi};
}

}  // namespace taskgeo
