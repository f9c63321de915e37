// What `verify` and `gc` report. verify checks the atlas as a reviewer would: the catalog's own
// integrity (SQLite's integrity and foreign-key checks, a known schema version), that every
// version row is consistent (versions numbered 1..n, parents, kinds, dependencies that exist and
// came earlier, sources that exist), and that every referenced blob exists and hashes to its name,
// with mask blobs decoded and checked against their mask hash. gc removes blobs nothing
// references and temp files whose writer is gone.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace cryoatlas::store {

struct VerifyReport {
    int schemaVersion = 0;
    int64_t sources = 0, entries = 0, versions = 0, events = 0;
    int64_t blobsChecked = 0, bytesChecked = 0;
    std::vector<std::string> problems;  ///< one line each; empty when the atlas is sound
    std::vector<std::string> unreferencedBlobs;  ///< not a problem: gc removes them
    int64_t abandonedTemps = 0;                  ///< temp files of killed writers (gc)
    bool ok() const { return problems.empty(); }
};

struct GcReport {
    int64_t blobsRemoved = 0, bytesRemoved = 0, tempsRemoved = 0;
    int64_t blobsKept = 0;
};

}  // namespace cryoatlas::store
