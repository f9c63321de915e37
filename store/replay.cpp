#include "store/replay.h"

#include <chrono>
#include <map>
#include <set>

#include "atlas/core/error.h"

namespace cryoatlas::store {

namespace {

using Key = std::pair<std::string, int64_t>;

}  // namespace

std::vector<ReplayOutcome> replay(const Atlas& atlas, const std::vector<VersionRef>& targets,
                                  const Recompute& recompute,
                                  const std::function<void(const ReplayOutcome&)>& onOutcome,
                                  const RecomputeHash& recomputeHash) {
    const std::vector<VersionRecord> all = atlas.allVersions();
    std::map<Key, const VersionRecord*> byKey;
    for (const VersionRecord& v : all) byKey[{v.entry, v.version}] = &v;

    std::set<Key> requested;
    if (targets.empty()) {
        for (const VersionRecord& v : all)
            if (v.kind == VersionKind::Mask) requested.insert({v.entry, v.version});
    }
    for (const VersionRef& t : targets) {
        if (t.version > 0) {
            const VersionRecord v = atlas.version(t);  // NotFoundError names what exists
            if (v.kind != VersionKind::Mask)
                throw UsageError(v.ref() + " is a " + versionKindName(v.kind) +
                                 " and has nothing to replay");
            requested.insert({v.entry, v.version});
        } else {
            bool any = false;
            for (const VersionRecord& v : atlas.history(t.entry))
                if (v.kind == VersionKind::Mask) {
                    requested.insert({v.entry, v.version});
                    any = true;
                }
            if (!any) throw UsageError("entry '" + t.entry + "' has no mask versions to replay");
        }
    }

    // The closure over dependencies, and how many versions still need each one.
    std::set<Key> needed = requested;
    std::map<Key, int> dependents;
    std::vector<Key> todo(requested.begin(), requested.end());
    while (!todo.empty()) {
        const Key k = todo.back();
        todo.pop_back();
        const auto it = byKey.find(k);
        if (it == byKey.end()) continue;  // reported when the dependent runs
        for (const VersionRef& d : it->second->dependencies) {
            const Key dk{d.entry, d.version};
            ++dependents[dk];
            if (needed.insert(dk).second) todo.push_back(dk);
        }
    }

    std::map<Key, Mask> recomputed;
    std::set<Key> failed;
    std::vector<ReplayOutcome> out;
    for (const VersionRecord& v : all) {
        const Key k{v.entry, v.version};
        if (!needed.count(k)) continue;
        ReplayOutcome o;
        o.version = atlas.version({v.entry, v.version});  // with its recipe
        o.requested = requested.count(k) > 0;
        const auto t0 = std::chrono::steady_clock::now();
        try {
            for (const VersionRef& d : v.dependencies) {
                const Key dk{d.entry, d.version};
                if (!byKey.count(dk))
                    throw VerificationError("it depends on " + formatVersionRef(d) +
                                            ", which is not in the atlas");
                if (failed.count(dk))
                    throw VerificationError("it depends on " + formatVersionRef(d) +
                                            ", which could not be replayed");
            }
            const DependencyMasks deps = [&](const VersionRef& d) -> const Mask& {
                const auto it = recomputed.find({d.entry, d.version});
                if (it == recomputed.end())
                    throw UsageError("the recipe of " + v.ref() + " uses " +
                                     formatVersionRef(d) + ", which its version does not list");
                return it->second;
            };
            const bool maskNeeded = dependents[k] > 0;
            Mask mask;
            if (recomputeHash && !maskNeeded) {
                o.recomputedHash = recomputeHash(o.version, deps);
            } else {
                mask = recompute(o.version, deps);
                o.recomputedHash = hashMask(mask);
            }
            o.matched = o.recomputedHash == v.maskHash;
            if (!o.matched && mask.empty()) {
                o.error = "the mask recomputed by slabs differs from the recorded one (replay "
                          "on the whole volume for the voxels that differ)";
            } else if (o.matched) {
                // The stored mask is what every reader of the version gets: it must decode to
                // the hash too. A damaged blob fails this version only; its dependents are
                // computed from the recomputed mask.
                try {
                    atlas.checkMaskBlob(v);
                } catch (const std::exception& e) {
                    o.matched = false;
                    o.error = e.what();
                }
            } else {
                const Mask stored = atlas.loadMask(v);
                if (stored.dims() != mask.dims())
                    throw VerificationError("the recomputed mask is on another grid");
                const MaskDelta delta = compareMasks(stored, mask);
                o.added = delta.added;
                o.removed = delta.removed;
            }
            if (maskNeeded) recomputed.emplace(k, std::move(mask));
        } catch (const CancelledError&) {
            throw;  // the requester stopped the replay: no outcome for this version
        } catch (const std::exception& e) {
            o.matched = false;
            o.error = e.what();
            failed.insert(k);
        }
        o.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        for (const VersionRef& d : v.dependencies) {
            const Key dk{d.entry, d.version};
            if (--dependents[dk] == 0) recomputed.erase(dk);
        }
        if (onOutcome) onOutcome(o);
        out.push_back(std::move(o));
    }
    return out;
}

}  // namespace cryoatlas::store
