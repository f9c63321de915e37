// A RecipeResolver for tests that run recipes in memory: sources by name (a recipe that pins a
// hash must pin the volume's), and entries NAME@1 as the whole run of
// examples/phantom/NAME.recipe.json (run once, what the demo commits as version 1).
// phantomSources() serves a phantom's RGB as "rgb" and its CT as "ct". Sources may be read from
// several threads once added; entries are run on first use, so run them before sharing.
#pragma once

#include <filesystem>
#include <map>
#include <string>

#include "atlas/core/error.h"
#include "atlas/core/hash.h"
#include "ingest/phantom.h"
#include "segment/recipe.h"
#include "segment/recipe_runner.h"

namespace cryoatlas::test {

class Sources : public segment::RecipeResolver {
public:
    void add(const std::string& name, AnyVolume v) {
        mHashes[name] = hashVolume(v);
        mVolumes[name] = std::move(v);
    }
    const AnyVolume& source(const segment::SourceRef& ref) override {
        const auto it = mVolumes.find(ref.name);
        if (it == mVolumes.end()) throw NotFoundError("no source " + ref.name);
        const std::string& hash = mHashes.at(ref.name);
        if (!ref.hash.empty() && ref.hash != hash)
            throw InputError("source " + ref.name + ": its hash differs from the recipe's: " + hash);
        return it->second;
    }
    Mask entryMask(const segment::EntryRef& ref) override {
        const std::filesystem::path path = std::filesystem::path(CRYOATLAS_SOURCE_DIR) / "examples" /
                                           "phantom" / (ref.name + ".recipe.json");
        if (ref.version != 1 || !std::filesystem::exists(path))
            throw NotFoundError("no entry " + ref.name);
        auto it = mEntries.find(ref.name);
        if (it == mEntries.end())
            it = mEntries.emplace(ref.name, segment::runRecipe(segment::readRecipe(path.string()), *this).mask)
                     .first;
        return it->second;
    }

private:
    std::map<std::string, AnyVolume> mVolumes;
    std::map<std::string, std::string> mHashes;
    std::map<std::string, Mask> mEntries;
};

inline Sources phantomSources(const ingest::Phantom& p) {
    Sources s;
    s.add("rgb", p.rgb);
    s.add("ct", p.ct);
    return s;
}

}  // namespace cryoatlas::test
