// Strict text parsing shared by the file readers and the CLI: whole-string numbers (no trailing
// junk, no NaN or Inf), comma or whitespace separated lists, trimming and case folding. Each
// parse function throws InputError with a message that starts with `what`.
#pragma once

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include <glm/glm.hpp>

namespace cryoatlas::text {

std::string_view trim(std::string_view s);
std::string lower(std::string_view s);
/// Splits on any of `separators`, dropping empty pieces.
std::vector<std::string> split(std::string_view s, std::string_view separators);
/// A finite double; rejects "nan", "inf", empty and trailing characters.
double parseDouble(std::string_view s, const std::string& what);
/// An integer in [lo, hi].
int64_t parseInt(std::string_view s, const std::string& what, int64_t lo = INT64_MIN,
                 int64_t hi = INT64_MAX);
/// Exactly `count` finite doubles separated by commas and/or whitespace.
std::vector<double> parseDoubles(std::string_view s, size_t count, const std::string& what);
/// A number for messages: up to 10 significant digits, "%.10g".
std::string formatNumber(double v);
/// Three finite doubles, "0.33,0.33,1".
glm::dvec3 parseVec3(std::string_view s, const std::string& what);

}  // namespace cryoatlas::text
