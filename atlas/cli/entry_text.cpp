#include "atlas/cli/entry_text.h"

#include <cstdio>

#include "atlas/core/text.h"

namespace cryoatlas::cli {

namespace {

std::string tagsText(const store::VersionRecord& v) {
    std::string t;
    for (const auto& tag : v.metadata.tags) t += (t.empty() ? "" : ",") + tag;
    return t.empty() ? "" : "[" + t + "]";
}

}  // namespace

std::string versionLine(const store::VersionRecord& v) {
    char buf[256];
    std::string s;
    if (v.kind == store::VersionKind::Mask) {
        std::snprintf(buf, sizeof buf, "%-28s mask  %10lld voxels %12.1f mm^3", v.ref().c_str(),
                      static_cast<long long>(v.stats.voxels), v.stats.volumeMm3);
    } else {
        std::snprintf(buf, sizeof buf, "%-28s %-9s", v.ref().c_str(), versionKindName(v.kind));
    }
    s = buf;
    if (!v.metadata.ontology.empty()) s += "  " + v.metadata.ontology;
    if (!v.metadata.partOf.empty()) s += "  part of " + v.metadata.partOf;
    if (!v.metadata.tags.empty()) s += "  " + tagsText(v);
    return s;
}

std::string versionBlock(const store::VersionRecord& v) {
    std::string s = v.ref() + " (" + versionKindName(v.kind) + ")\n";
    s += "  committed " + v.createdAt + " by " + v.author + " (event " + std::to_string(v.eventId) +
         ")\n";
    s += "  message   " + (v.message.empty() ? std::string("(none)") : v.message) + "\n";
    s += "  parent    " + (v.parentVersion ? v.entry + "@" + std::to_string(*v.parentVersion)
                                          : std::string("(first version)")) + "\n";
    if (!v.metadata.ontology.empty()) s += "  ontology  " + v.metadata.ontology + "\n";
    if (!v.metadata.partOf.empty()) s += "  part of   " + v.metadata.partOf + "\n";
    if (!v.metadata.tags.empty()) s += "  tags      " + tagsText(v) + "\n";
    if (v.kind != store::VersionKind::Mask) return s;
    char buf[256];
    s += "  source    " + v.source + "\n";
    std::snprintf(buf, sizeof buf, "  mask      %lld voxels, %.1f mm^3\n",
                  static_cast<long long>(v.stats.voxels), v.stats.volumeMm3);
    s += buf;
    if (!v.stats.empty) {
        std::snprintf(buf, sizeof buf,
                      "  bounds    voxels (%lld,%lld,%lld)-(%lld,%lld,%lld), mm (%.1f,%.1f,%.1f)-"
                      "(%.1f,%.1f,%.1f)\n",
                      static_cast<long long>(v.stats.minVoxel[0]), static_cast<long long>(v.stats.minVoxel[1]),
                      static_cast<long long>(v.stats.minVoxel[2]), static_cast<long long>(v.stats.maxVoxel[0]),
                      static_cast<long long>(v.stats.maxVoxel[1]), static_cast<long long>(v.stats.maxVoxel[2]),
                      v.stats.minMm.x, v.stats.minMm.y, v.stats.minMm.z, v.stats.maxMm.x,
                      v.stats.maxMm.y, v.stats.maxMm.z);
        s += buf;
    }
    s += "  hash      " + v.maskHash + "\n";
    s += "  blob      " + v.blob + "\n";
    if (!v.dependencies.empty()) {
        s += "  uses     ";
        for (const auto& d : v.dependencies) s += " " + store::formatVersionRef(d);
        s += "\n";
    }
    return s;
}

}  // namespace cryoatlas::cli
