// ls over a large atlas: 1,000 entries with 10 versions each (10,000 versions), spread under 20
// groups, each with tags and an ontology id. Times the catalog queries that `cryoatlas ls` runs
// (all entries, a name glob, a tag, a part-of subtree, a world box, the state at a past event),
// in process and as the whole `cryoatlas ls` command, beside the same command's bare start-up
// (`cryoatlas --version`). Goal: ls <= 50 ms.
// Usage: bench_atlas_ls [DIR [ENTRIES [VERSIONS]]]; DIR is reused when it already holds the atlas.
#include <cstdio>
#include <cstdlib>
#include <string>

#include "atlas/core/hash.h"
#include "bench_arguments.h"
#include "bench_support.h"
#include "store/atlas.h"

using namespace cryoatlas;
namespace fs = std::filesystem;

namespace {

const Dims kDims{64, 64, 64};

Mask boxMask(int64_t i, int64_t grow) {
    Mask m(kDims);
    const int64_t x0 = (i * 7) % 48, y0 = (i * 13) % 48, z0 = (i * 29) % 48;
    for (int64_t z = z0; z < z0 + 8 + grow; ++z)
        for (int64_t y = y0; y < y0 + 8 + grow; ++y)
            for (int64_t x = x0; x < x0 + 8 + grow; ++x) m.set(x, y, z, true);
    return m;
}

store::Atlas build(const fs::path& dir, int entries, int versions) {
    if (fs::exists(dir / "atlas.db")) {
        store::Atlas a = store::Atlas::open(dir);
        if (int64_t(a.allVersions().size()) >= int64_t(entries) * versions + 20) return a;
        fs::remove_all(dir);
    }
    store::Atlas a = store::Atlas::create(dir);
    store::SourceRecord s;
    s.name = "rgb";
    s.modality = "rgb";
    s.voxelType = VoxelType::Rgb8;
    s.dims = kDims;
    s.geometry.spacing = {0.5, 0.5, 1.0};
    s.contentHash = sha256Hex("bench source");
    s.provenance = {{"kind", "bench"}};
    a.addSource(s, [](const fs::path& p, store::SourceRecord&) {
        std::FILE* f = std::fopen(p.c_str(), "wb");
        std::fclose(f);
        return std::string();
    });
    for (int g = 0; g < 20; ++g) {
        store::CommitRequest rq;
        rq.entry = "system_" + std::to_string(g);
        a.commitGroup(rq);
    }
    std::printf("building %d entries x %d versions in %s ...\n", entries, versions, dir.c_str());
    const double t = bench::medianSeconds(1, [&] {
        for (int v = 1; v <= versions; ++v)
            for (int e = 0; e < entries; ++e) {
                store::CommitRequest rq;
                rq.entry = "organ_" + std::to_string(e);
                rq.message = "version " + std::to_string(v) + " of organ " + std::to_string(e);
                rq.source = "rgb";
                rq.recipe = {{"format", "bench"}, {"entry", rq.entry}, {"version", v}};
                if (v == 1) {
                    rq.partOf = "system_" + std::to_string(e % 20);
                    rq.ontology = "FMA:" + std::to_string(10000 + e);
                    rq.tags = std::vector<std::string>{e % 2 ? "odd" : "even", "organ"};
                }
                a.commitMask(rq, boxMask(e, v % 2));
            }
    });
    std::printf("  %.1f s (%.2f ms per commit)\n", t, t * 1e3 / (double(entries) * versions));
    return a;
}

double wholeProcess(const std::string& args) {
    const std::string cmd = std::string("'") + CRYOATLAS_BINARY + "' " + args + " >/dev/null 2>&1";
    return bench::medianSeconds(11, [&] {
        if (std::system(cmd.c_str()) != 0) std::printf("  failed: %s\n", cmd.c_str());
    });
}

}  // namespace

int main(int argc, char** argv) {
    bench::Arguments args(argc, argv, "[DIR [ENTRIES [VERSIONS]]]");
    const fs::path dir =
        args.positional().value_or((fs::temp_directory_path() / "cryoatlas-bench-ls").string());
    const auto number = [&](const char* what, int fallback) {
        const auto v = args.positional();
        return v ? int(args.integerFrom(what, *v, 1, 1000000)) : fallback;
    };
    const int entries = number("ENTRIES", 1000);
    const int versions = number("VERSIONS", 10);
    args.finish();
    store::Atlas atlas = build(dir, entries, versions);
    const int64_t midEvent = atlas.lastEventId() / 2;

    struct Case {
        const char* what;
        store::EntryQuery q;
        std::string args;
    };
    std::vector<Case> cases(6);
    cases[0] = {"all entries", {}, ""};
    cases[1].what = "glob organ_1*";
    cases[1].q.nameGlob = "organ_1*";
    cases[1].args = "'organ_1*'";
    cases[2].what = "tag odd";
    cases[2].q.tags = {"odd"};
    cases[2].args = "--tag odd";
    cases[3].what = "under system_3";
    cases[3].q.under = "system_3";
    cases[3].args = "--under system_3";
    cases[4].what = "overlaps box";
    cases[4].q.overlaps = store::WorldBox{{0, 0, 0}, {8, 8, 16}};
    cases[4].args = "--overlaps 0,0,0,8,8,16";
    cases[5].what = "as of mid event";
    cases[5].q.asOfEvent = midEvent;
    cases[5].args = "--as-of " + std::to_string(midEvent);

    const double startup = wholeProcess("--version");
    std::printf("\n%zu versions; cryoatlas start-up alone (--version): %.1f ms\n",
                atlas.allVersions().size(), startup * 1e3);
    std::printf("%-18s %8s %12s %14s %10s\n", "query", "found", "in-process", "whole command",
                "goal 50ms");
    for (const Case& c : cases) {
        size_t found = 0;
        const double inProcess = bench::medianSeconds(21, [&] { found = atlas.query(c.q).size(); });
        const double whole = wholeProcess("ls '" + dir.string() + "' " + c.args);
        std::printf("%-18s %8zu %9.2f ms %11.1f ms %10s\n", c.what, found, inProcess * 1e3,
                    whole * 1e3, inProcess <= 0.05 ? (whole <= 0.05 ? "met" : "in-proc") : "missed");
    }
    return 0;
}
