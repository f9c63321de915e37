#include "atlas/app/phantom.h"

#include <chrono>
#include <filesystem>

#include "atlas/core/error.h"
#include "atlas/core/hash.h"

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

}  // namespace cryoatlas::app
