// MetaImage (ITK/VTK MetaIO). The header is "Key = Value" lines; ElementDataFile comes last and
// either names a data file beside the header (.mhd + .raw/.zraw) or is LOCAL, in which case the
// data starts right after that line (.mha). CompressedData = True means one zlib stream that runs
// to the end of the file (CompressedDataSize is not trusted; see below). The geometry comes from
// ElementSpacing (else ElementSize), Offset (alias Origin, Position) and TransformMatrix (alias
// Rotation, Orientation), whose values are the index axes' unit directions one after another, as
// ITK's MetaImageIO reads them. Keys and True/False are matched without case; keys that do not
// affect the voxels are ignored.
#include "ingest/metaimage.h"

#include <map>
#include <optional>

#include "atlas/core/error.h"
#include "atlas/core/text.h"
#include "ingest/raw_decode.h"

namespace cryoatlas::ingest {

namespace fs = std::filesystem;

namespace {

struct MetaHeader {
    std::string file;
    std::map<std::string, std::string> fields;  // lower-case key -> value
    size_t dataOffset = 0;                      // just after the ElementDataFile line

    // The value of the first of `keys` present, or nullptr.
    const std::string* get(std::initializer_list<const char*> keys) const {
        for (const char* k : keys)
            if (const auto it = fields.find(text::lower(k)); it != fields.end()) return &it->second;
        return nullptr;
    }
    std::string what(const std::string& key) const { return file + ": MetaImage field " + key; }
    bool flag(const char* key, bool fallback) const {
        const std::string* v = get({key});
        if (!v) return fallback;
        const std::string s = text::lower(*v);
        if (s == "true" || s == "1") return true;
        if (s == "false" || s == "0") return false;
        throw InputError(what(key) + ": '" + *v + "'; valid: True, False");
    }
};

MetaHeader parseHeader(const std::string& text, const std::string& file) {
    MetaHeader h;
    h.file = file;
    std::string_view line;
    int lineNo = 0;
    for (size_t pos = 0;;) {
        const size_t next = nextLine(text, pos, line);
        if (next == std::string_view::npos) break;
        pos = next;
        ++lineNo;
        if (text::trim(line).empty()) continue;
        const size_t eq = line.find('=');
        if (eq == std::string_view::npos)
            throw InputError(file + ": header line " + std::to_string(lineNo) + " ('" +
                             std::string(line.substr(0, 60)) +
                             "') is not 'Key = Value' (is this a MetaImage file?)");
        const std::string key = text::lower(text::trim(line.substr(0, eq)));
        if (!h.fields.emplace(key, std::string(text::trim(line.substr(eq + 1)))).second)
            throw InputError(file + ": MetaImage field " +
                             std::string(text::trim(line.substr(0, eq))) + " appears twice");
        if (key == "elementdatafile") {
            h.dataOffset = next;
            return h;
        }
    }
    throw InputError(file +
                     ": the MetaImage header has no ElementDataFile line (it must be the "
                     "last field, within the first " +
                     std::to_string(kMaxHeaderBytes) + " bytes)");
}

SampleType parseElementType(const std::string& value, const std::string& what) {
    static const std::map<std::string, SampleType> names = {
        {"MET_CHAR", SampleType::Int8},       {"MET_UCHAR", SampleType::UInt8},
        {"MET_SHORT", SampleType::Int16},     {"MET_USHORT", SampleType::UInt16},
        {"MET_INT", SampleType::Int32},       {"MET_UINT", SampleType::UInt32},
        {"MET_LONG", SampleType::Int32},      {"MET_ULONG", SampleType::UInt32},
        {"MET_LONG_LONG", SampleType::Int64}, {"MET_ULONG_LONG", SampleType::UInt64},
        {"MET_FLOAT", SampleType::Float32},   {"MET_DOUBLE", SampleType::Float64},
    };
    // ITK writes multi-channel images as MET_UCHAR_ARRAY with ElementNumberOfChannels.
    std::string key = std::string(text::trim(value));
    for (char& c : key) c = char(std::toupper(static_cast<unsigned char>(c)));
    if (key.size() > 6 && key.ends_with("_ARRAY")) key.resize(key.size() - 6);
    const auto it = names.find(key);
    if (it == names.end())
        throw InputError(what + ": unknown element type '" + value +
                         "'; valid: MET_UCHAR, MET_CHAR, MET_USHORT, MET_SHORT, MET_UINT, MET_INT, "
                         "MET_ULONG, MET_LONG, MET_ULONG_LONG, MET_LONG_LONG, MET_FLOAT, "
                         "MET_DOUBLE");
    return it->second;
}

Geometry readGeometry(const MetaHeader& h, int ndims) {
    glm::dvec3 spacing(1.0), origin(0.0);
    glm::dmat3 direction(1.0);
    if (const auto* s = h.get({"ElementSpacing", "ElementSize"})) {
        const auto v = text::parseDoubles(*s, size_t(ndims), h.what("ElementSpacing"));
        for (int a = 0; a < ndims; ++a) spacing[a] = v[size_t(a)];
    }
    if (const auto* o = h.get({"Offset", "Origin", "Position"})) {
        const auto v = text::parseDoubles(*o, size_t(ndims), h.what("Offset"));
        for (int a = 0; a < ndims; ++a) origin[a] = v[size_t(a)];
    }
    if (const auto* m = h.get({"TransformMatrix", "Rotation", "Orientation"})) {
        const auto v = text::parseDoubles(*m, size_t(ndims * ndims), h.what("TransformMatrix"));
        for (int c = 0; c < ndims; ++c)
            for (int r = 0; r < ndims; ++r) direction[c][r] = v[size_t(c * ndims + r)];
    }
    // Unit directions from the matrix; the spacing exactly as written (validated later).
    Geometry g = geometryFromAxes(direction, origin, h.what("TransformMatrix"));
    g.spacing = spacing;
    return g;
}


// The header, and where the data lies, in `raw`. With `decoded` given, compressed data is inflated
// whole into it (the whole-volume read); without, `raw` describes the compressed stream.
void describeMetaImage(const fs::path& path, RawFileData& raw, std::optional<AnyVolume>* decoded) {
    const std::string file = path.string();
    const MetaHeader h = parseHeader(readFilePrefix(path, kMaxHeaderBytes), file);

    if (const auto* o = h.get({"ObjectType"}); o && text::lower(*o) != "image")
        throw InputError(h.what("ObjectType") + ": '" + *o + "'; valid: Image");
    if (!h.flag("BinaryData", true))
        throw InputError(h.what("BinaryData") + ": ASCII data is not supported; valid: True");
    const auto* ndimsText = h.get({"NDims"});
    const auto* dimSize = h.get({"DimSize"});
    const auto* elementType = h.get({"ElementType"});
    if (!ndimsText || !dimSize || !elementType)
        throw InputError(file + ": the MetaImage header needs NDims, DimSize and ElementType");
    const int ndims = int(text::parseInt(*ndimsText, h.what("NDims"), 2, 3));

    RawLayout layout;
    const auto sizes = text::split(*dimSize, " \t,");
    if (int(sizes.size()) != ndims)
        throw InputError(h.what("DimSize") + ": '" + *dimSize + "' must have " +
                         std::to_string(ndims) + " sizes (NDims)");
    layout.dims = {1, 1, 1};
    for (int a = 0; a < ndims; ++a)
        layout.dims[size_t(a)] = text::parseInt(sizes[size_t(a)], h.what("DimSize"), 1, kMaxSize);
    layout.type = parseElementType(*elementType, h.what("ElementType"));
    if (const auto* c = h.get({"ElementNumberOfChannels"}))
        layout.channels = int(text::parseInt(*c, h.what("ElementNumberOfChannels"), 1, 64));
    layout.bigEndian = h.flag("BinaryDataByteOrderMSB", h.flag("ElementByteOrderMSB", false));
    const Geometry geometry = readGeometry(h, ndims);

    const bool compressed = h.flag("CompressedData", false);
    int64_t headerSize = 0;
    if (const auto* hs = h.get({"HeaderSize"}))
        headerSize = text::parseInt(*hs, h.what("HeaderSize"), -1, kMaxSize);

    const std::string dataFile = *h.get({"ElementDataFile"});
    const bool local = text::lower(dataFile) == "local";
    const auto words = text::split(dataFile, " \t");
    if (words.empty()) throw InputError(h.what("ElementDataFile") + ": empty; name the data file");
    if (text::lower(words[0]) == "list" ||
        (dataFile.find('%') != std::string::npos && words.size() >= 3))
        throw InputError(h.what("ElementDataFile") + ": '" + dataFile +
                         "' (several data files) is not supported; valid: LOCAL or one file name");
    const fs::path dataPath = local                              ? path
                              : fs::path(dataFile).is_absolute() ? fs::path(dataFile)
                                                                 : path.parent_path() / dataFile;
    const std::string what = local ? file : file + " (data file " + dataPath.string() + ")";
    if (local && headerSize != 0)
        throw InputError(h.what("HeaderSize") + ": " + std::to_string(headerSize) +
                         " with LOCAL data is not supported; valid: 0");

    if (compressed) {
        if (headerSize != 0)
            throw InputError(h.what("HeaderSize") + ": " + std::to_string(headerSize) +
                             " with compressed data is not supported; valid: 0");
        // The stream runs to the end of the file, and its own end marker and checksum decide
        // where it stops. CompressedDataSize is not trusted: real files carry stale values
        // (VTK's frogtissue.mhd says 260020 for a 262087-byte stream).
        if (decoded) {
            const auto bytes = readFileRest(dataPath, local ? h.dataOffset : 0);
            *decoded = inflateRaw(bytes.data(), bytes.size(), layout, geometry, what);
            return;
        }
        raw.compressed = true;
        raw.extra = ExtraBytes::Reject;
    }
    raw.layout = layout;
    raw.geometry = geometry;
    raw.what = what;
    raw.path = local ? path : dataPath;
    raw.offset = local ? int64_t(h.dataOffset) : headerSize;
    if (!raw.compressed) raw.extra = local ? ExtraBytes::Allow : ExtraBytes::Reject;
}

}  // namespace

AnyVolume readMetaImage(const fs::path& path) {
    RawFileData raw;
    std::optional<AnyVolume> decoded;
    describeMetaImage(path, raw, &decoded);
    return decoded ? std::move(*decoded) : readRawFile(raw);
}

std::unique_ptr<SlabReader> openMetaImage(const fs::path& path) {
    RawFileData raw;
    describeMetaImage(path, raw, nullptr);
    return openRawFile(raw);
}

}  // namespace cryoatlas::ingest
