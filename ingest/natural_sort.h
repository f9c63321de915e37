// Natural ordering of file names: runs of digits compare by value, so "2.png" sorts before
// "10.png" (the frog's colour photos are not zero-padded). Ties on value ("7" and "007") fall back
// to the plain byte order so that the order is total and deterministic.
#pragma once

#include <filesystem>
#include <string_view>
#include <vector>

namespace cryoatlas::ingest {

/// True when a sorts before b in natural order.
bool naturalLess(std::string_view a, std::string_view b);
/// Sorts paths by natural order of their file names, then of their full paths.
void naturalSort(std::vector<std::filesystem::path>& paths);

}  // namespace cryoatlas::ingest
