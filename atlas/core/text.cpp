#include "atlas/core/text.h"

#include <cctype>
#include <charconv>
#include <cmath>
#include <cstdio>

#include "atlas/core/error.h"

namespace cryoatlas::text {

std::string_view trim(std::string_view s) {
    while (!s.empty() && std::isspace(static_cast<unsigned char>(s.front()))) s.remove_prefix(1);
    while (!s.empty() && std::isspace(static_cast<unsigned char>(s.back()))) s.remove_suffix(1);
    return s;
}

std::string lower(std::string_view s) {
    std::string out(s);
    for (char& c : out) c = char(std::tolower(static_cast<unsigned char>(c)));
    return out;
}

std::vector<std::string> split(std::string_view s, std::string_view separators) {
    std::vector<std::string> out;
    size_t start = 0;
    while (start <= s.size()) {
        const size_t end = s.find_first_of(separators, start);
        const std::string_view piece = s.substr(start, end == std::string_view::npos ? s.npos
                                                                                   : end - start);
        if (!piece.empty()) out.emplace_back(piece);
        if (end == std::string_view::npos) break;
        start = end + 1;
    }
    return out;
}

double parseDouble(std::string_view s, const std::string& what) {
    const std::string_view t = trim(s);
    double v = 0;
    const char* first = t.data();
    if (!t.empty() && *first == '+') ++first;
    const auto [ptr, ec] = std::from_chars(first, t.data() + t.size(), v);
    if (t.empty() || ec != std::errc() || ptr != t.data() + t.size())
        throw InputError(what + ": '" + std::string(t) + "' is not a number");
    if (!std::isfinite(v)) throw InputError(what + ": '" + std::string(t) + "' is not finite");
    return v;
}

int64_t parseInt(std::string_view s, const std::string& what, int64_t lo, int64_t hi) {
    const std::string_view t = trim(s);
    int64_t v = 0;
    const char* first = t.data();
    if (!t.empty() && *first == '+') ++first;
    const auto [ptr, ec] = std::from_chars(first, t.data() + t.size(), v);
    if (t.empty() || ec != std::errc() || ptr != t.data() + t.size())
        throw InputError(what + ": '" + std::string(t) + "' is not an integer");
    if (v < lo || v > hi)
        throw InputError(what + ": " + std::to_string(v) + " is outside [" + std::to_string(lo) +
                         ", " + std::to_string(hi) + "]");
    return v;
}

std::vector<double> parseDoubles(std::string_view s, size_t count, const std::string& what) {
    const auto parts = split(s, ", \t");
    if (parts.size() != count)
        throw InputError(what + ": expected " + std::to_string(count) + " numbers, got '" +
                         std::string(trim(s)) + "'");
    std::vector<double> out;
    for (const auto& p : parts) out.push_back(parseDouble(p, what));
    return out;
}

std::string formatNumber(double v) {
    char buf[40];
    std::snprintf(buf, sizeof buf, "%.10g", v);
    return buf;
}

glm::dvec3 parseVec3(std::string_view s, const std::string& what) {
    const auto v = parseDoubles(s, 3, what);
    return {v[0], v[1], v[2]};
}

}  // namespace cryoatlas::text
