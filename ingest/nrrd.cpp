// NRRD (teem, http://teem.sourceforge.net/nrrd/format.html). The header is "NRRD000N", then
// "field: value" lines, comments ("#") and key/value pairs ("key:=value") up to a blank line;
// attached data follows it, a detached header names its data with "data file:". The reader maps
// the layout fields (type, dimension, sizes, kinds, endian, encoding, byte skip) to a RawLayout and
// the orientation fields ("space directions" + "space origin", else "spacings") to a Geometry, and
// leaves decoding to raw_decode. Fields that do not change the voxels (content, labels, units,
// thicknesses, ...) are ignored. The writer emits the subset that the reader and teem/3D Slicer/ITK
// all agree on; the registration of a Geometry has no NRRD field and is not written.
#include "ingest/nrrd.h"

#include <algorithm>
#include <charconv>
#include <cstring>
#include <fstream>
#include <map>
#include <set>

#include "atlas/core/error.h"
#include "atlas/core/text.h"
#include "ingest/compression.h"
#include "ingest/raw_decode.h"

namespace cryoatlas::ingest {

namespace fs = std::filesystem;

namespace {

struct NrrdHeader {
    std::string file;                           // for messages
    std::map<std::string, std::string> fields;  // normalized name -> value
    std::vector<std::pair<std::string, std::string>> keyValues;  // "key:=value" lines, in order
    bool ended = false;                         // a blank line ended the header
    size_t dataOffset = 0;                      // attached data starts here

    const std::string* get(const std::string& name) const {
        const auto it = fields.find(name);
        return it == fields.end() ? nullptr : &it->second;
    }
    std::string what(const std::string& field) const {
        return file + ": NRRD field '" + field + "'";
    }
};

// Field names are compared without case and spaces: "data file" == "datafile".
std::string normalizeField(std::string_view name) {
    std::string out;
    for (char c : text::lower(name))
        if (c != ' ' && c != '\t') out += c;
    return out;
}

NrrdHeader parseHeader(const std::string& text, const std::string& file, uint64_t fileBytes) {
    NrrdHeader h;
    h.file = file;
    std::string_view line;
    size_t pos = nextLine(text, 0, line);
    if (pos == std::string_view::npos || line.size() != 8 || line.substr(0, 7) != "NRRD000" ||
        line[7] < '1' || line[7] > '5')
        throw InputError(file + ": not a NRRD file (the first line must be NRRD0001 to NRRD0005)");
    int lineNo = 1;
    for (;;) {
        const size_t next = nextLine(text, pos, line);
        if (next == std::string_view::npos) break;
        ++lineNo;
        if (line.empty()) {
            h.ended = true;
            h.dataOffset = next;
            return h;
        }
        pos = next;
        if (line.front() == '#') continue;
        if (const size_t kv = line.find(":="); kv != std::string_view::npos) {
            h.keyValues.emplace_back(std::string(line.substr(0, kv)), std::string(line.substr(kv + 2)));
            continue;
        }
        const size_t colon = line.find(':');
        if (colon == std::string_view::npos)
            throw InputError(file + ": header line " + std::to_string(lineNo) + " ('" +
                             std::string(line.substr(0, 60)) + "') is not 'field: value'");
        const std::string name = normalizeField(line.substr(0, colon));
        // "data file: LIST" makes the rest of the header a list of file names.
        if (const auto words = text::split(line.substr(colon + 1), " \t");
            name == "datafile" && !words.empty() && text::lower(words[0]) == "list" &&
            words.size() <= 2)
            throw InputError(h.what("data file") +
                             ": 'LIST' (several data files) is not supported; name one file");
        if (!h.fields.emplace(name, std::string(text::trim(line.substr(colon + 1)))).second)
            throw InputError(file + ": NRRD field '" +
                             std::string(text::trim(line.substr(0, colon))) + "' appears twice");
    }
    // No blank line: fine for a detached header that is the whole file, else the header is
    // too long or was cut off.
    if (fileBytes > text.size())
        throw InputError(file + ": no blank line ends the NRRD header within its first " +
                         std::to_string(kMaxHeaderBytes) + " bytes");
    h.dataOffset = text.size();
    return h;
}

SampleType parseType(const std::string& value, const std::string& what) {
    struct Names {
        SampleType type;
        std::vector<std::string> names;  // teem's spellings
    };
    static const std::vector<Names> table = {
        {SampleType::Int8, {"signed char", "int8", "int8_t"}},
        {SampleType::UInt8, {"uchar", "unsigned char", "uint8", "uint8_t"}},
        {SampleType::Int16,
         {"short", "short int", "signed short", "signed short int", "int16", "int16_t"}},
        {SampleType::UInt16,
         {"ushort", "unsigned short", "unsigned short int", "uint16", "uint16_t"}},
        {SampleType::Int32, {"int", "signed int", "int32", "int32_t"}},
        {SampleType::UInt32, {"uint", "unsigned int", "uint32", "uint32_t"}},
        {SampleType::Int64,
         {"longlong", "long long", "long long int", "signed long long", "signed long long int",
          "int64", "int64_t"}},
        {SampleType::UInt64,
         {"ulonglong", "unsigned long long", "unsigned long long int", "uint64", "uint64_t"}},
        {SampleType::Float32, {"float"}},
        {SampleType::Float64, {"double"}},
    };
    std::string key;  // lower case, single spaces
    for (const auto& word : text::split(text::lower(value), " \t"))
        key += (key.empty() ? "" : " ") + word;
    for (const auto& entry : table)
        if (std::find(entry.names.begin(), entry.names.end(), key) != entry.names.end())
            return entry.type;
    throw InputError(what + ": unknown type '" + value +
                     "'; valid: int8, uint8 (uchar), int16 (short), uint16 (ushort), int32 "
                     "(int), uint32 (uint), int64, uint64, float, double");
}

NrrdEncoding parseEncoding(const std::string& value, const std::string& what) {
    const std::string v = text::lower(value);
    if (v == "raw") return NrrdEncoding::Raw;
    if (v == "gzip" || v == "gz") return NrrdEncoding::Gzip;
    throw InputError(what + ": encoding '" + value + "' is not supported; valid: raw, gzip (gz)");
}

// Kinds that mark an axis of samples within a voxel rather than an axis of space.
bool isChannelKind(const std::string& kind) {
    static const std::set<std::string> spatial = {"domain", "space", "time", "none", "???"};
    return spatial.count(text::lower(kind)) == 0;
}

// "(1,0,0) none (0,1,0)": one entry per token, nullopt for "none".
std::vector<std::optional<std::vector<double>>> parseVectors(const std::string& value,
                                                             const std::string& what) {
    std::vector<std::optional<std::vector<double>>> out;
    size_t i = 0;
    while (i < value.size()) {
        if (value[i] == ' ' || value[i] == '\t') {
            ++i;
            continue;
        }
        if (value[i] == '(') {
            const size_t close = value.find(')', i);
            if (close == std::string::npos)
                throw InputError(what + ": missing ')' in '" + value + "'");
            std::vector<double> v;
            for (const auto& part : text::split(value.substr(i + 1, close - i - 1), ", \t"))
                v.push_back(text::parseDouble(part, what));
            if (v.size() < 2 || v.size() > 3)
                throw InputError(what + ": vectors must have 2 or 3 components, got '" +
                                 value.substr(i, close - i + 1) + "'");
            out.emplace_back(std::move(v));
            i = close + 1;
            continue;
        }
        const size_t end = value.find_first_of(" \t", i);
        const std::string word = value.substr(i, end == std::string::npos ? end : end - i);
        if (text::lower(word) != "none")
            throw InputError(what + ": expected '(x,y,z)' or 'none', got '" + word + "'");
        out.emplace_back(std::nullopt);
        i = end == std::string::npos ? value.size() : end;
    }
    return out;
}

glm::dvec3 toVec3(const std::vector<double>& v) { return {v[0], v[1], v.size() > 2 ? v[2] : 0.0}; }

// Index axis of the file (0 .. dimension-1) for each spatial axis x, y (, z).
struct Axes {
    int channels = 1;
    std::vector<int> spatial;
};

// With `allowList`, a first axis of kind "list" is a list of layers (3D Slicer's overlapping
// segments): `channels` is then the number of layers, whatever it is.
Axes channelAxes(const NrrdHeader& h, const std::vector<int64_t>& sizes, bool allowList = false) {
    const int dim = int(sizes.size());
    std::vector<std::string> kinds;
    if (const auto* k = h.get("kinds")) {
        kinds = text::split(*k, " \t");
        if (int(kinds.size()) != dim)
            throw InputError(h.what("kinds") + ": " + std::to_string(kinds.size()) +
                             " kinds for dimension " + std::to_string(dim));
    }
    Axes a;
    const bool firstIsChannel = dim == 4 || (!kinds.empty() && isChannelKind(kinds[0]));
    const bool list = allowList && !kinds.empty() && text::lower(kinds[0]) == "list";
    if (list && dim != 4)
        throw InputError(h.what("kinds") + ": a list of layers needs dimension 4 (layers, x, y, z)");
    if (list) {
        if (sizes[0] > 256)
            throw InputError(h.what("sizes") + ": " + std::to_string(sizes[0]) +
                             " layers; valid: 1 to 256");
        a.channels = int(sizes[0]);
    } else if (firstIsChannel) {
        if (sizes[0] != 3)
            throw InputError(h.what("sizes") + ": the first axis holds " +
                             std::to_string(sizes[0]) +
                             " channels per voxel; valid: 3 (RGB), or a scalar volume of "
                             "dimension 2 or 3");
        a.channels = 3;
    }
    for (int i = firstIsChannel ? 1 : 0; i < dim; ++i) {
        if (!kinds.empty() && isChannelKind(kinds[size_t(i)]))
            throw InputError(h.what("kinds") + ": axis " + std::to_string(i) + " has kind '" +
                             kinds[size_t(i)] +
                             "'; only the first axis may hold channels (the others must be "
                             "domain or space)");
        a.spatial.push_back(i);
    }
    return a;
}

int spaceDimension(const NrrdHeader& h) {
    if (const auto* s = h.get("spacedimension"))
        return int(text::parseInt(*s, h.what("space dimension"), 2, 3));
    if (const auto* s = h.get("space")) {
        const std::string v = text::lower(*s);
        if (v.find("time") != std::string::npos || v == "rast" || v == "last" || v == "lpst" ||
            v == "scanner-xyzt")
            throw InputError(h.what("space") + ": '" + *s +
                             "' has a time axis; only 3-D spaces are supported");
        return 3;
    }
    return 0;  // not given
}

Geometry readGeometry(const NrrdHeader& h, const Axes& axes, int dimension) {
    const int spatial = int(axes.spatial.size());
    glm::dmat3 columns(1.0);
    glm::dvec3 origin(0.0);
    const int spaceDim = spaceDimension(h);
    auto checkLength = [&](const std::vector<double>& v, const std::string& field) {
        if (spaceDim != 0 && int(v.size()) != spaceDim)
            throw InputError(h.what(field) + ": vectors must have " + std::to_string(spaceDim) +
                             " components (the space dimension)");
    };
    if (const auto* o = h.get("spaceorigin")) {
        const auto vs = parseVectors(*o, h.what("space origin"));
        if (vs.size() != 1 || !vs[0])
            throw InputError(h.what("space origin") + ": expected one vector '(x,y,z)'");
        checkLength(*vs[0], "space origin");
        origin = toVec3(*vs[0]);
    }
    if (const auto* d = h.get("spacedirections")) {
        const auto vs = parseVectors(*d, h.what("space directions"));
        if (int(vs.size()) != dimension)
            throw InputError(h.what("space directions") + ": " + std::to_string(vs.size()) +
                             " entries for dimension " + std::to_string(dimension));
        if (axes.channels != 1 && vs[0])
            throw InputError(h.what("space directions") +
                             ": the channel axis must have direction 'none'");
        for (int s = 0; s < spatial; ++s) {
            const auto& v = vs[size_t(axes.spatial[size_t(s)])];
            if (!v)
                throw InputError(h.what("space directions") + ": spatial axis " +
                                 std::to_string(axes.spatial[size_t(s)]) +
                                 " needs a vector, not 'none'");
            checkLength(*v, "space directions");
            columns[s] = toVec3(*v);
        }
    } else if (const auto* sp = h.get("spacings")) {
        const auto parts = text::split(*sp, " \t");
        if (int(parts.size()) != dimension)
            throw InputError(h.what("spacings") + ": " + std::to_string(parts.size()) +
                             " spacings for dimension " + std::to_string(dimension));
        for (int s = 0; s < spatial; ++s) {
            // A negative spacing runs the axis backwards.
            const double v =
                text::parseDouble(parts[size_t(axes.spatial[size_t(s)])], h.what("spacings"));
            columns[s] = glm::dvec3(0.0);
            columns[s][s] = v;
        }
    }
    if (spatial == 2) {
        const glm::dvec3 n = glm::cross(columns[0], columns[1]);
        const double len = glm::length(n);
        columns[2] = len > 0.0 ? n / len : glm::dvec3(0, 0, 1);
    }
    return geometryFromAxes(columns, origin, h.file);
}

RawLayout readLayout(const NrrdHeader& h, std::vector<int64_t>& sizes, Axes& axes,
                     bool allowList = false) {
    const auto* type = h.get("type");
    const auto* dimension = h.get("dimension");
    const auto* sizeText = h.get("sizes");
    if (!type || !dimension || !sizeText)
        throw InputError(h.file + ": the NRRD header needs the fields type, dimension and sizes");
    const int dim = int(text::parseInt(*dimension, h.what("dimension"), 1, 16));
    if (dim < 2 || dim > 4)
        throw InputError(h.what("dimension") + ": " + std::to_string(dim) +
                         "; valid: 2 or 3 (scalar), 3 or 4 with a first axis of 3 channels (RGB)");
    for (const auto& s : text::split(*sizeText, " \t"))
        sizes.push_back(text::parseInt(s, h.what("sizes"), 1, kMaxSize));
    if (int(sizes.size()) != dim)
        throw InputError(h.what("sizes") + ": " + std::to_string(sizes.size()) +
                         " sizes for dimension " + std::to_string(dim));
    axes = channelAxes(h, sizes, allowList);
    if (axes.spatial.size() < 2 || axes.spatial.size() > 3)
        throw InputError(h.what("dimension") + ": " + std::to_string(axes.spatial.size()) +
                         " spatial axes; valid: 2 or 3");

    RawLayout l;
    l.type = parseType(*type, h.what("type"));
    l.channels = axes.channels;
    for (size_t s = 0; s < 3; ++s)
        l.dims[s] = s < axes.spatial.size() ? sizes[size_t(axes.spatial[s])] : 1;
    if (const auto* e = h.get("endian")) {
        const std::string v = text::lower(*e);
        if (v != "little" && v != "big")
            throw InputError(h.what("endian") + ": '" + *e + "'; valid: little, big");
        l.bigEndian = v == "big";
    } else if (sampleBytes(l.type) > 1) {
        throw InputError(h.file + ": the NRRD header needs an 'endian' field (little or big) " +
                         "for type '" + *type + "'");
    }
    return l;
}

fs::path dataFilePath(const NrrdHeader& h, const fs::path& headerPath) {
    const std::string value = *h.get("datafile");
    const auto words = text::split(value, " \t");
    if (words.empty()) throw InputError(h.what("data file") + ": empty; name the data file");
    if (value.find('%') != std::string::npos && words.size() >= 4)
        throw InputError(h.what("data file") +
                         ": a numbered file pattern is not supported; name one file");
    const fs::path p(value);
    return p.is_absolute() ? p : headerPath.parent_path() / p;
}

// Writes numbers so that they read back bit for bit.
std::string formatNumber(double v) {
    char buf[64];
    const auto res = std::to_chars(buf, buf + sizeof(buf), v);
    return std::string(buf, res.ptr);
}

std::string formatVector(const glm::dvec3& v) {
    std::string s(1, '(');
    s += formatNumber(v.x) + "," + formatNumber(v.y) + "," + formatNumber(v.z);
    return s += ')';
}

// The NRRD type of a voxel type's samples (Rgb8 is three uint8 samples).
const char* nrrdTypeName(VoxelType t) {
    switch (t) {
        case VoxelType::UInt16:
            return "uint16";
        case VoxelType::Float32:
            return "float";
        case VoxelType::UInt8:
        case VoxelType::Rgb8:
            break;
    }
    return "uint8";
}

}  // namespace

namespace {

// What the header says about the data: its layout (with a leading "list" axis folded into x when
// `layers`), geometry and place, and whether it is gzip-compressed.
struct NrrdData {
    RawFileData raw;
    bool gzip = false;
    uint64_t start = 0;  ///< where a gzip stream starts
    int layerCount = 1;
};

NrrdData describeNrrd(const fs::path& path, bool layers, NrrdLayers* extras) {
    const std::string file = path.string();
    const uint64_t size = fileSize(path);
    const NrrdHeader h = parseHeader(readFilePrefix(path, kMaxHeaderBytes), file, size);
    if (extras) {
        extras->keyValues = h.keyValues;
        if (const auto* space = h.get("space")) extras->space = *space;
    }

    std::vector<int64_t> sizes;
    Axes axes;
    NrrdData d;
    RawLayout& layout = d.raw.layout;
    layout = readLayout(h, sizes, axes, layers);
    d.raw.geometry = readGeometry(h, axes, int(sizes.size()));
    const auto* kinds = h.get("kinds");
    const bool list = layers && sizes.size() == 4 && kinds &&
                      text::lower(text::split(*kinds, " \t")[0]) == "list";
    d.layerCount = list ? layout.channels : 1;
    if (list) {
        layout.dims[0] *= d.layerCount;
        layout.channels = 1;
    }
    if (!h.get("encoding"))
        throw InputError(file + ": the NRRD header needs an 'encoding' field (raw or gzip)");
    d.gzip = parseEncoding(*h.get("encoding"), h.what("encoding")) == NrrdEncoding::Gzip;

    if (const auto* ls = h.get("lineskip"); ls && text::parseInt(*ls, h.what("line skip")) != 0)
        throw InputError(h.what("line skip") + ": '" + *ls + "' is not supported; valid: 0");
    int64_t byteSkip = 0;
    if (const auto* bs = h.get("byteskip"))
        byteSkip = text::parseInt(*bs, h.what("byte skip"), -1, kMaxSize);
    if (d.gzip && byteSkip != 0)
        throw InputError(h.what("byte skip") + ": " + std::to_string(byteSkip) +
                         " is not supported with gzip encoding; valid: 0");

    const bool detached = h.get("datafile") != nullptr;
    if (!detached && !h.ended)
        throw InputError(file + ": the NRRD header has no 'data file' field, and no blank line " +
                         "before attached data");
    d.raw.path = detached ? dataFilePath(h, path) : path;
    d.raw.what = detached ? file + " (data file " + d.raw.path.string() + ")" : file;
    d.start = detached ? 0 : h.dataOffset;
    d.raw.offset = byteSkip < 0 ? -1 : int64_t(d.start) + byteSkip;
    d.raw.extra = detached ? ExtraBytes::Reject : ExtraBytes::Allow;
    return d;
}

AnyVolume readNrrdVoxels(const NrrdData& d) {
    if (!d.gzip) return readRawFile(d.raw);
    const auto compressed = readFileRest(d.raw.path, d.start);
    return inflateRaw(compressed.data(), compressed.size(), d.raw.layout, d.raw.geometry,
                      d.raw.what);
}

// The whole read. With `layers`, a first axis of kind "list" is decoded as that many scalar
// layers (its samples interleaved per voxel, so the data is read as one volume L times as wide
// and then split), and the key/value pairs are kept.
std::vector<AnyVolume> readNrrdData(const fs::path& path, bool layers, NrrdLayers* extras) {
    const NrrdData d = describeNrrd(path, layers, extras);
    const int layerCount = d.layerCount;
    const Geometry& geometry = d.raw.geometry;
    AnyVolume all = readNrrdVoxels(d);
    std::vector<AnyVolume> out;
    if (layerCount > 1) {
        std::visit(
            [&](const auto& vol) {
                using V = std::decay_t<decltype(vol)>;
                const Dims d{vol.dim(0) / layerCount, vol.dim(1), vol.dim(2)};
                for (int l = 0; l < layerCount; ++l) {
                    V layer(d, {}, geometry);
                    for (int64_t z = 0; z < d[2]; ++z)
                        for (int64_t y = 0; y < d[1]; ++y)
                            for (int64_t x = 0; x < d[0]; ++x)
                                layer(x, y, z) = vol(x * layerCount + l, y, z);
                    out.emplace_back(std::move(layer));
                }
            },
            all);
    } else {
        out.push_back(std::move(all));
    }
    return out;
}

}  // namespace

AnyVolume readNrrd(const fs::path& path) { return std::move(readNrrdData(path, false, nullptr)[0]); }

std::unique_ptr<SlabReader> openNrrd(const fs::path& path) {
    const NrrdData d = describeNrrd(path, false, nullptr);
    if (!d.gzip) return openRawFile(d.raw);
    RawFileData gz = d.raw;
    gz.compressed = true;
    gz.offset = int64_t(d.start);
    gz.extra = ExtraBytes::Reject;  // as inflateRaw: the stream holds the voxels exactly
    return openRawFile(gz);
}

NrrdLayers readNrrdLayers(const fs::path& path) {
    NrrdLayers out;
    out.layers = readNrrdData(path, true, &out);
    for (const AnyVolume& v : out.layers)
        if (voxelTypeOf(v) == VoxelType::Rgb8)
            throw InputError(path.string() + ": holds colour (RGB) voxels; a label volume needs "
                             "scalar labels");
    return out;
}

NrrdRawLayout probeRawNrrd(const fs::path& path) {
    const std::string file = path.string();
    const uint64_t size = fileSize(path);
    const NrrdHeader h = parseHeader(readFilePrefix(path, kMaxHeaderBytes), file, size);
    std::vector<int64_t> sizes;
    Axes axes;
    const RawLayout layout = readLayout(h, sizes, axes);
    if (h.get("datafile"))
        throw InputError(file + ": the NRRD data is in a detached file; only attached raw data "
                                "can be mapped in place");
    if (!h.ended)
        throw InputError(file + ": no blank line ends the NRRD header, so no data is attached");
    const auto* encoding = h.get("encoding");
    if (!encoding || parseEncoding(*encoding, h.what("encoding")) != NrrdEncoding::Raw)
        throw InputError(h.what("encoding") + ": '" + (encoding ? *encoding : std::string()) +
                         "'; only raw data can be mapped in place");
    int64_t byteSkip = 0;
    if (const auto* bs = h.get("byteskip"))
        byteSkip = text::parseInt(*bs, h.what("byte skip"), 0, kMaxSize);
    if (const auto* ls = h.get("lineskip"); ls && text::parseInt(*ls, h.what("line skip")) != 0)
        throw InputError(h.what("line skip") + ": '" + *ls + "' is not supported; valid: 0");

    NrrdRawLayout out;
    if (layout.channels == 3 && layout.type == SampleType::UInt8)
        out.type = VoxelType::Rgb8;
    else if (layout.channels == 1 && layout.type == SampleType::UInt8)
        out.type = VoxelType::UInt8;
    else if (layout.channels == 1 && layout.type == SampleType::UInt16)
        out.type = VoxelType::UInt16;
    else if (layout.channels == 1 && layout.type == SampleType::Float32)
        out.type = VoxelType::Float32;
    else
        throw InputError(h.what("type") + ": " + std::to_string(layout.channels) + " x " +
                         std::string(sampleTypeName(layout.type)) +
                         " samples need converting; only uint8, uint16, float and 3 x uint8 "
                         "(RGB) can be mapped in place");
    out.dims = layout.dims;
    out.geometry = readGeometry(h, axes, int(sizes.size()));
    out.geometry.validate(file);  // as readNrrd does: axes that are not orthogonal are refused
    out.bigEndian = layout.bigEndian && voxelBytes(out.type) > 1;
    out.dataOffset = uint64_t(h.dataOffset) + uint64_t(byteSkip);
    out.dataBytes = uint64_t(rawByteCount(layout, file));
    if (size < out.dataOffset || size - out.dataOffset < out.dataBytes)
        throw InputError(file + ": the NRRD header promises " + std::to_string(out.dataBytes) +
                         " bytes of data, but " +
                         std::to_string(size > out.dataOffset ? size - out.dataOffset : 0) +
                         " follow it (truncated)");
    return out;
}

std::string nrrdHeader(VoxelType type, const Dims& d, const Geometry& g, NrrdEncoding encoding,
                       const NrrdExtras& extras, size_t n) {
    const bool rgb = type == VoxelType::Rgb8;
    const bool list = n > 1;
    std::string header =
        "NRRD0004\n# Complete NRRD file format specification at:\n"
        "# http://teem.sourceforge.net/nrrd/format.html\n";
    header += std::string("type: ") + nrrdTypeName(type) + "\n";
    header += rgb || list ? "dimension: 4\n" : "dimension: 3\n";
    header += extras.space.empty() ? std::string("space dimension: 3\n")
                                   : "space: " + extras.space + "\n";
    header += std::string("sizes: ") + (rgb ? "3 " : list ? std::to_string(n) + " " : "") +
              std::to_string(d[0]) + " " + std::to_string(d[1]) + " " + std::to_string(d[2]) + "\n";
    header += std::string("space directions: ") + (rgb || list ? "none " : "");
    for (int c = 0; c < 3; ++c)
        header += formatVector(g.direction[c] * g.spacing[c]) + (c < 2 ? " " : "\n");
    header += std::string("kinds: ") + (rgb ? "RGB-color " : list ? "list " : "") +
              "domain domain domain\n";
    header += "endian: little\n";
    header += encoding == NrrdEncoding::Gzip ? "encoding: gzip\n" : "encoding: raw\n";
    header += "space origin: " + formatVector(g.origin) + "\n";
    for (const auto& [key, value] : extras.keyValues) header += key + ":=" + value + "\n";
    if (encoding == NrrdEncoding::Raw) {
        // A comment pads the header so that raw data starts on a 64-byte boundary: readers can
        // then memory-map the samples and load them in place (probeRawNrrd), whatever their type.
        const size_t used = header.size() + 1;  // with the blank line that ends the header
        size_t pad = (64 - used % 64) % 64;
        if (pad < 2) pad += 64;
        header += "#" + std::string(pad - 2, ' ') + "\n";
    }
    header += "\n";
    return header;
}

void writeNrrd(const AnyVolume& volume, const fs::path& path, NrrdEncoding encoding) {
    writeNrrdLayers({volume}, path, {}, encoding);
}

void writeNrrdLayers(const std::vector<AnyVolume>& layers, const fs::path& path,
                     const NrrdExtras& extras, NrrdEncoding encoding) {
    if (layers.empty()) throw UsageError(path.string() + ": no volume to write as NRRD");
    const AnyVolume& volume = layers.front();
    const Dims& d = dimsOf(volume);
    if (voxelCount(d) <= 0)
        throw UsageError(path.string() + ": cannot write an empty volume (" + formatDims(d) +
                         ") as NRRD");
    const Geometry& g = geometryOf(volume);
    g.validate(path.string());
    const VoxelType type = voxelTypeOf(volume);
    const bool rgb = type == VoxelType::Rgb8;
    const size_t n = layers.size();
    for (const AnyVolume& l : layers)
        if (voxelTypeOf(l) != type || dimsOf(l) != d || !(geometryOf(l) == g) || (rgb && n > 1))
            throw UsageError(path.string() + ": NRRD layers must be scalar volumes of one type, "
                                             "dims and geometry");
    const bool list = n > 1;
    for (const auto& [key, value] : extras.keyValues)
        if (key.empty() || key.find(":=") != std::string::npos ||
            key.find_first_of("\n\r") != std::string::npos ||
            value.find_first_of("\n\r") != std::string::npos)
            throw UsageError(path.string() + ": NRRD key/value pair '" + key +
                             "' must be one line and its key must not contain ':='");

    const std::string header = nrrdHeader(type, d, g, encoding, extras, n);

    const uint8_t* bytes = bytesOf(volume);
    size_t count = byteCount(volume);
    std::vector<uint8_t> copy;
    if (list) {
        // Layers interleave per voxel: the list axis is the fastest.
        const size_t sample = voxelBytes(type);
        copy.resize(count * n);
        for (size_t l = 0; l < n; ++l) {
            const uint8_t* src = bytesOf(layers[l]);
            for (size_t i = 0, v = 0; i < count; i += sample, ++v)
                std::memcpy(copy.data() + (v * n + l) * sample, src + i, sample);
        }
        bytes = copy.data();
        count = copy.size();
    }
    if constexpr (std::endian::native == std::endian::big) {
        if (list) throw UsageError(path.string() + ": layered NRRD needs a little-endian host");
        copy = littleEndianBytes(volume);
        bytes = copy.data();
    }
    if (encoding == NrrdEncoding::Gzip) {
        copy = gzipBytes(bytes, count);
        bytes = copy.data();
        count = copy.size();
    }

    std::ofstream f(path, std::ios::binary | std::ios::trunc);
    if (!f) throw IoError(path.string() + ": cannot open the file for writing");
    f.write(header.data(), std::streamsize(header.size()));
    f.write(reinterpret_cast<const char*>(bytes), std::streamsize(count));
    f.close();
    if (!f) throw IoError(path.string() + ": writing the NRRD file failed");
}

}  // namespace cryoatlas::ingest
