#include "ingest/natural_sort.h"

#include <algorithm>
#include <cctype>

namespace cryoatlas::ingest {

namespace {
bool isDigit(char c) { return std::isdigit(static_cast<unsigned char>(c)) != 0; }
}  // namespace

bool naturalLess(std::string_view a, std::string_view b) {
    size_t i = 0, j = 0;
    while (i < a.size() && j < b.size()) {
        if (isDigit(a[i]) && isDigit(b[j])) {
            // Compare digit runs by value: skip leading zeros, then longer run is larger.
            size_t ie = i, je = j;
            while (ie < a.size() && isDigit(a[ie])) ++ie;
            while (je < b.size() && isDigit(b[je])) ++je;
            size_t is = i, js = j;
            while (is + 1 < ie && a[is] == '0') ++is;
            while (js + 1 < je && b[js] == '0') ++js;
            const std::string_view da = a.substr(is, ie - is), db = b.substr(js, je - js);
            if (da.size() != db.size()) return da.size() < db.size();
            if (da != db) return da < db;
            i = ie;
            j = je;
        } else {
            if (a[i] != b[j]) return static_cast<unsigned char>(a[i]) < static_cast<unsigned char>(b[j]);
            ++i;
            ++j;
        }
    }
    if ((a.size() - i) != (b.size() - j)) return (a.size() - i) < (b.size() - j);
    return a < b;  // equal by value ("7" vs "007"): byte order keeps the order total
}

void naturalSort(std::vector<std::filesystem::path>& paths) {
    std::stable_sort(paths.begin(), paths.end(), [](const auto& x, const auto& y) {
        const std::string fx = x.filename().string(), fy = y.filename().string();
        if (fx != fy) return naturalLess(fx, fy);
        return naturalLess(x.string(), y.string());
    });
}

}  // namespace cryoatlas::ingest
