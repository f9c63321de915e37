// How entry versions read on a terminal: one line per version for ls and log, a block for show.
#pragma once

#include <string>

#include "store/entry_record.h"

namespace cryoatlas::cli {

/// "liver@3  mask  123456 voxels  1234.5 mm^3  FMA:7197  part of digestive-system  [organ]".
std::string versionLine(const store::VersionRecord& v);
/// Everything recorded about one version, the recipe excepted.
std::string versionBlock(const store::VersionRecord& v);

}  // namespace cryoatlas::cli
