#include "atlas/app/phantom.h"

#include <chrono>
#include <filesystem>
#include <optional>

#include "atlas/core/error.h"
#include "atlas/app/source_io.h"
#include "atlas/core/hash.h"
#include "ingest/label_grid.h"
#include "store/atlas.h"

namespace cryoatlas::app {

namespace fs = std::filesystem;

void requireFreshDirectory(const std::string& dir, const std::string& what, const std::string& field) {
    std::error_code ec;
    if (fs::exists(dir, ec) && (!fs::is_directory(dir, ec) || !fs::is_empty(dir, ec)))
        throw UsageError(what + " " + dir + " exists and is not empty; remove it or choose another",
                         field);
}

nlohmann::json toJson(const PhantomResult& r) {
    return {{"out", r.out},
            {"seed", r.seed},
            {"rgb", {{"dims", r.rgbDims}, {"hash", r.rgbHash}}},
            {"ct", {{"dims", r.ctDims}, {"hash", r.ctHash}}},
            {"labels", {{"dims", r.labelDims}, {"hash", r.labelHash}}},
            {"objects", r.objects},
            {"generateSeconds", r.generateSeconds},
            {"writeSeconds", r.writeSeconds}};
}

PhantomResult makePhantom(const PhantomRequest& rq, const Execution& exec) {
    requireFreshDirectory(rq.out, "phantom output");
    const bool existed = fs::exists(rq.out);
    const auto t0 = std::chrono::steady_clock::now();
    try {
        return exec.run([&] {
            const ingest::Phantom ph = ingest::makePhantom(rq.phantom, exec.progress());
            const auto t1 = std::chrono::steady_clock::now();
            ingest::writePhantom(ph, rq.out, exec.progress());
            const auto t2 = std::chrono::steady_clock::now();
            PhantomResult r;
            r.out = rq.out;
            r.seed = rq.phantom.seed;
            r.description = ph.description;
            r.rgbDims = ph.rgb.dims();
            r.ctDims = ph.ct.dims();
            r.labelDims = ph.labels.dims();
            r.rgbHash = hashVolume(ph.rgb);
            r.ctHash = hashVolume(ph.ct);
            r.labelHash = hashVolume(ph.labels);
            r.objects = ph.description.value("objects", nlohmann::json::array()).size();
            r.generateSeconds = std::chrono::duration<double>(t1 - t0).count();
            r.writeSeconds = std::chrono::duration<double>(t2 - t1).count();
            return r;
        });
    } catch (...) {
        std::error_code ec;
        if (existed) {
            for (const auto& e : fs::directory_iterator(rq.out, ec)) fs::remove_all(e.path(), ec);
        } else {
            fs::remove_all(rq.out, ec);
        }
        throw;
    }
}

nlohmann::json toJson(const PhantomIntoResult& r) {
    return {{"source", store::sourceToJson(r.source)},
            {"truth", r.truth.empty() ? nlohmann::json(nullptr) : nlohmann::json(r.truth)},
            {"labelHash", r.labelHash},
            {"voxelsByLabel", r.voxelsByLabel},
            {"objects", r.objects},
            {"seconds", r.seconds}};
}

PhantomIntoResult makePhantomInto(const PhantomIntoRequest& rq, const Execution& exec) {
    if (!rq.truth.empty() && fs::exists(rq.truth))
        throw UsageError("truth file " + rq.truth + " exists; remove it or choose another", "truth");
    store::Atlas atlas = store::Atlas::open(rq.atlas);
    const auto t0 = std::chrono::steady_clock::now();
    try {
        return exec.run([&] {
            const ingest::PhantomOptions& o = rq.phantom;
            std::optional<ingest::LabelGridBuilder> truth;
            ingest::PhantomColourReader reader(o, [&](int64_t z0, const Volume<uint8_t>& labels) {
                truth->add(z0, labels);
            });
            truth.emplace(reader.dims(), reader.geometry());
            SourceStream stream;
            if (rq.slabBytes > 0) stream.slabBytes = rq.slabBytes;
            PhantomIntoResult r;
            r.objects = ingest::phantomObjects(o.seed).size();
            const nlohmann::json provenance = {
                {"kind", "phantom"},
                {"generator", "cryoatlas phantom"},
                {"seed", o.seed},
                {"size", {o.size[0], o.size[1], o.size[2]}},
                {"supersample", o.supersample},
                {"sensorNoise", o.sensorNoise},
                {"slabArtefacts", o.slabArtefacts}};
            // The truth is complete once every slice was made: it is written then, before the
            // source's row, so that a failure leaves neither.
            const auto completeTruth = [&](nlohmann::json& p) {
                ingest::LabelGridBuilder::Result labels = truth->finish();
                r.labelHash = labels.contentHash;
                r.voxelsByLabel = labels.voxelsByLabel;
                p["labelHash"] = r.labelHash;
                if (rq.truth.empty()) return;
                std::vector<std::string> names;
                for (const auto& object : ingest::phantomObjects(o.seed)) names.push_back(object.name);
                ingest::writeLabelGrids(labels.grids, names, rq.truth,
                                        {{"cryoatlas-phantom-seed", std::to_string(o.seed)},
                                         {"cryoatlas-source", rq.name},
                                         {"cryoatlas-label-hash", r.labelHash}});
                r.truth = rq.truth;
                p["truth"] = fs::absolute(rq.truth).string();
            };
            r.source = storeSource(atlas, rq.name, "rgb", reader, reader.geometry(), provenance,
                                   stream, exec.progress(), completeTruth);
            r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
            return r;
        });
    } catch (...) {
        std::error_code ec;
        if (!rq.truth.empty()) fs::remove(rq.truth, ec);
        throw;
    }
}

}  // namespace cryoatlas::app
