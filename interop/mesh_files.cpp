#include "interop/mesh_files.h"

#include <cstring>
#include <fstream>
#include <map>
#include <vector>

#include <tiny_gltf.h>

#include "atlas/core/error.h"

namespace cryoatlas::interop {

namespace fs = std::filesystem;

namespace {

glm::vec3 faceNormal(const TriangleMesh& m, const std::array<uint32_t, 3>& t) {
    const glm::vec3 n =
        glm::cross(m.points[t[1]] - m.points[t[0]], m.points[t[2]] - m.points[t[0]]);
    const float len = glm::length(n);
    return len > 0.0f ? n / len : glm::vec3(0.0f);
}

void writeStl(const TriangleMesh& m, const fs::path& path, const std::string& name) {
    std::vector<char> bytes(84 + 50 * m.triangles.size(), 0);
    const std::string header = ("cryoatlas " + name + " (world mm, LPS)").substr(0, 79);
    std::memcpy(bytes.data(), header.data(), header.size());
    const uint32_t count = uint32_t(m.triangles.size());
    std::memcpy(bytes.data() + 80, &count, 4);
    char* p = bytes.data() + 84;
    for (const auto& t : m.triangles) {
        const glm::vec3 n = faceNormal(m, t);
        std::memcpy(p, &n[0], 12);
        for (int k = 0; k < 3; ++k) std::memcpy(p + 12 + 12 * k, &m.points[t[size_t(k)]][0], 12);
        p += 50;
    }
    std::ofstream f(path, std::ios::binary | std::ios::trunc);
    if (!f) throw IoError(path.string() + ": cannot open the file for writing");
    f.write(bytes.data(), std::streamsize(bytes.size()));
    f.close();
    if (!f) throw IoError(path.string() + ": writing the STL file failed");
}

void writeObj(const TriangleMesh& m, const fs::path& path, const std::string& name) {
    std::ofstream f(path, std::ios::binary | std::ios::trunc);
    if (!f) throw IoError(path.string() + ": cannot open the file for writing");
    f << "# cryoatlas entry " << name << ": world mm (LPS: +x left, +y posterior, +z superior)\n";
    f << "o " << name << "\n";
    char line[128];
    for (const auto& v : m.points) {
        std::snprintf(line, sizeof line, "v %.9g %.9g %.9g\n", v.x, v.y, v.z);
        f << line;
    }
    for (const auto& t : m.triangles)
        f << "f " << t[0] + 1 << ' ' << t[1] + 1 << ' ' << t[2] + 1 << '\n';
    f.close();
    if (!f) throw IoError(path.string() + ": writing the OBJ file failed");
}

void writeGltf(const TriangleMesh& m, const fs::path& path, const std::string& name,
               const glm::dvec3& colour) {
    const std::vector<glm::vec3> normals = vertexNormals(m);  // for shading
    glm::vec3 lo(0.0f), hi(0.0f);
    if (!m.points.empty()) lo = hi = m.points[0];
    for (const auto& p : m.points) lo = glm::min(lo, p), hi = glm::max(hi, p);

    tinygltf::Model model;
    model.asset.version = "2.0";
    model.asset.generator = "cryoatlas";
    tinygltf::Buffer buffer;
    const size_t posBytes = m.points.size() * 12, idxBytes = m.triangles.size() * 12;
    buffer.data.resize(2 * posBytes + idxBytes);
    std::memcpy(buffer.data.data(), m.points.data(), posBytes);
    std::memcpy(buffer.data.data() + posBytes, normals.data(), posBytes);
    std::memcpy(buffer.data.data() + 2 * posBytes, m.triangles.data(), idxBytes);
    model.buffers.push_back(std::move(buffer));

    auto view = [&](size_t offset, size_t length, int target) {
        tinygltf::BufferView v;
        v.buffer = 0;
        v.byteOffset = offset;
        v.byteLength = length;
        v.target = target;
        model.bufferViews.push_back(v);
        return int(model.bufferViews.size() - 1);
    };
    auto accessor = [&](int bufferView, int componentType, size_t count, int type) {
        tinygltf::Accessor a;
        a.bufferView = bufferView;
        a.componentType = componentType;
        a.count = count;
        a.type = type;
        model.accessors.push_back(a);
        return int(model.accessors.size() - 1);
    };
    const int pos = accessor(view(0, posBytes, TINYGLTF_TARGET_ARRAY_BUFFER),
                             TINYGLTF_COMPONENT_TYPE_FLOAT, m.points.size(), TINYGLTF_TYPE_VEC3);
    model.accessors[size_t(pos)].minValues = {lo.x, lo.y, lo.z};
    model.accessors[size_t(pos)].maxValues = {hi.x, hi.y, hi.z};
    const int nrm = accessor(view(posBytes, posBytes, TINYGLTF_TARGET_ARRAY_BUFFER),
                             TINYGLTF_COMPONENT_TYPE_FLOAT, m.points.size(), TINYGLTF_TYPE_VEC3);
    const int idx = accessor(view(2 * posBytes, idxBytes, TINYGLTF_TARGET_ELEMENT_ARRAY_BUFFER),
                             TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT, m.triangles.size() * 3,
                             TINYGLTF_TYPE_SCALAR);

    tinygltf::Material material;
    material.name = name;
    material.pbrMetallicRoughness.baseColorFactor = {colour.r, colour.g, colour.b, 1.0};
    material.pbrMetallicRoughness.metallicFactor = 0.0;
    material.pbrMetallicRoughness.roughnessFactor = 0.6;
    material.doubleSided = false;
    model.materials.push_back(material);

    tinygltf::Primitive prim;
    prim.attributes["POSITION"] = pos;
    prim.attributes["NORMAL"] = nrm;
    prim.indices = idx;
    prim.material = 0;
    prim.mode = TINYGLTF_MODE_TRIANGLES;
    tinygltf::Mesh mesh;
    mesh.name = name;
    mesh.primitives.push_back(prim);
    model.meshes.push_back(mesh);

    tinygltf::Node node;
    node.name = name;
    node.mesh = 0;
    // Column-major: glTF (x, y, z) = 0.001 * (LPS x, LPS z, -LPS y).
    node.matrix = {0.001, 0, 0, 0, 0, 0, -0.001, 0, 0, 0.001, 0, 0, 0, 0, 0, 1};
    model.nodes.push_back(node);
    tinygltf::Scene scene;
    scene.name = name;
    scene.nodes.push_back(0);
    model.scenes.push_back(scene);
    model.defaultScene = 0;

    std::string ext = path.extension().string();
    for (char& ch : ext) ch = char(std::tolower(static_cast<unsigned char>(ch)));
    const bool binary = ext == ".glb";
    tinygltf::TinyGLTF writer;
    if (!writer.WriteGltfSceneToFile(&model, path.string(), true, true, !binary, binary))
        throw IoError(path.string() + ": writing the glTF file failed");
}

}  // namespace

const char* meshFormatName(MeshFormat format) {
    switch (format) {
        case MeshFormat::Stl:
            return "stl";
        case MeshFormat::Obj:
            return "obj";
        case MeshFormat::Gltf:
            return "gltf";
    }
    return "stl";
}

const char* meshFormatExtension(MeshFormat format) {
    switch (format) {
        case MeshFormat::Stl:
            return ".stl";
        case MeshFormat::Obj:
            return ".obj";
        case MeshFormat::Gltf:
            return ".gltf";
    }
    return ".stl";
}

void writeMesh(const TriangleMesh& mesh, MeshFormat format, const fs::path& path,
               const std::string& name, const glm::dvec3& colour) {
    switch (format) {
        case MeshFormat::Stl:
            return writeStl(mesh, path, name);
        case MeshFormat::Obj:
            return writeObj(mesh, path, name);
        case MeshFormat::Gltf:
            return writeGltf(mesh, path, name, colour);
    }
}

TriangleMesh readBinaryStl(const fs::path& path) {
    std::ifstream f(path, std::ios::binary);
    if (!f) throw NotFoundError(path.string() + ": cannot open the STL file");
    const std::vector<char> bytes((std::istreambuf_iterator<char>(f)),
                                  std::istreambuf_iterator<char>());
    if (bytes.size() < 84)
        throw InputError(path.string() + ": truncated binary STL (" + std::to_string(bytes.size()) +
                         " bytes; the header needs 84)");
    uint32_t count = 0;
    std::memcpy(&count, bytes.data() + 80, 4);
    if (uint64_t(bytes.size()) != 84 + 50 * uint64_t(count))
        throw InputError(path.string() + ": binary STL says " + std::to_string(count) +
                         " triangles, which need " + std::to_string(84 + 50 * uint64_t(count)) +
                         " bytes, but the file has " + std::to_string(bytes.size()));
    TriangleMesh m;
    std::map<std::array<uint32_t, 3>, uint32_t> index;  // bit patterns -> vertex
    for (uint32_t t = 0; t < count; ++t) {
        std::array<uint32_t, 3> tri{};
        for (int k = 0; k < 3; ++k) {
            std::array<uint32_t, 3> bits;
            std::memcpy(bits.data(), bytes.data() + 84 + 50 * size_t(t) + 12 + 12 * size_t(k), 12);
            auto [it, added] = index.emplace(bits, uint32_t(m.points.size()));
            if (added) {
                glm::vec3 p;
                std::memcpy(&p[0], bits.data(), 12);
                m.points.push_back(p);
            }
            tri[size_t(k)] = it->second;
        }
        m.triangles.push_back(tri);
    }
    return m;
}

}  // namespace cryoatlas::interop
