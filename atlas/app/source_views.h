// Memory-mapped views of an atlas's sources, for the renderer and the slice views: each source's
// raw NRRD blob is mapped read-only (MADV_RANDOM, so the kernel reads only the pages that samples
// touch rather than reading ahead) and wrapped in a render::SourceField whose owner unmaps it; a
// blob whose samples are misaligned for their type or byte-swapped cannot be viewed in place and
// is decoded into memory instead (reported as not mapped). A source is opened once per cache,
// whoever asks; the cache is safe to share between threads (a server keeps one per atlas).
#pragma once

#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "render/source_field.h"
#include "store/atlas.h"

namespace cryoatlas::app {

class SourceViews {
public:
    explicit SourceViews(const store::Atlas& atlas) : mAtlas(atlas) {}

    /// The catalog row of a source (NotFoundError when unknown).
    store::SourceRecord record(const std::string& name);
    /// The field of a source, mapped on first use. VerificationError when its blob is missing,
    /// damaged or not what the catalog says.
    std::shared_ptr<render::SourceField> field(const std::string& name);
    /// The RGB source to texture from when an entry's own source is not colour: `requested`, else
    /// the atlas's first RGB source; empty when there is none.
    std::string textureSourceName(const std::string& requested);

    struct Opened {
        std::string name;
        store::SourceRecord record;
        std::shared_ptr<render::SourceField> field;
        bool mapped = false;
    };
    /// Every source opened so far, by name.
    std::vector<Opened> opened() const;

private:
    const store::Atlas& mAtlas;
    mutable std::mutex mMutex;
    std::map<std::string, store::SourceRecord> mRecords;
    std::map<std::string, Opened> mOpen;
    bool mRgbLooked = false;
    std::string mRgb;
};

}  // namespace cryoatlas::app
