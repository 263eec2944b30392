#pragma once
// Strict parsing of the small textual values users type: numbers, comma
// lists, ranges. Every failure throws Error naming the value and what was
// expected, so the CLI can print it as one line.
#include <Eigen/Core>
#include <string>
#include <vector>

namespace taskgeo {

// The shortest decimal text that reads back as value ("0.2", "1e-300"): for
// messages that quote a number the user typed.
std::string FormatNumber(double value);
// The entries of v joined by `separator`, each with `precision` significant
// digits (printf's %.{precision}g), or by FormatNumber when precision is 0:
// the one formatter of vectors in messages and reports.
std::string FormatVector(const Eigen::VectorXd& v, int precision = 0, const std::string& separator = ", ");

// A finite double; rejects trailing garbage, NaN and infinities.
double ParseFinite(const std::string& text, const std::string& what);
// "x,y,..." of finite doubles; expected_size 0 accepts any non-empty list.
std::vector<double> ParseVector(const std::string& text, const std::string& what, size_t expected_size = 0);
// "lo:hi" with lo < hi.
std::pair<double, double> ParseRange(const std::string& text, const std::string& what);

}  // namespace taskgeo
