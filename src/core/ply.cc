#include "core/ply.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <fstream>
#include <sstream>

#include "core/atomic_file.h"
#include "core/error.h"
#include "core/input_file.h"

namespace refold {
namespace {

// The largest PLY file read (docs/reliability.md): a 640x480 cloud is under 4 MiB in binary.
// Element and list counts are then checked against the bytes the file has left, so nothing is
// allocated that the file cannot fill.
constexpr uint64_t kMaxPlyBytes = 64ull << 20;

enum class Type { kChar, kUChar, kShort, kUShort, kInt, kUInt, kFloat, kDouble };

Type ParseType(const std::string& t, const std::string& path) {
  if (t == "char" || t == "int8") return Type::kChar;
  if (t == "uchar" || t == "uint8") return Type::kUChar;
  if (t == "short" || t == "int16") return Type::kShort;
  if (t == "ushort" || t == "uint16") return Type::kUShort;
  if (t == "int" || t == "int32") return Type::kInt;
  if (t == "uint" || t == "uint32") return Type::kUInt;
  if (t == "float" || t == "float32") return Type::kFloat;
  if (t == "double" || t == "float64") return Type::kDouble;
  throw InputError(path + ": unknown PLY property type '" + t + "'");
}

int TypeSize(Type t) {
  switch (t) {
    case Type::kChar: case Type::kUChar: return 1;
    case Type::kShort: case Type::kUShort: return 2;
    case Type::kInt: case Type::kUInt: case Type::kFloat: return 4;
    case Type::kDouble: return 8;
  }
  return 0;
}

struct Property {
  std::string name;
  Type type = Type::kFloat;
  bool is_list = false;
  Type count_type = Type::kUChar;
};

struct Element {
  std::string name;
  long count = 0;
  std::vector<Property> props;
};

// Reads binary or ASCII values one at a time from the body.
class BodyReader {
 public:
  BodyReader(const std::string& bytes, size_t pos, bool ascii, const std::string& path)
      : bytes_(bytes), pos_(pos), ascii_(ascii), path_(path) {}

  /// Bytes of the body not read yet.
  size_t Remaining() const { return pos_ < bytes_.size() ? bytes_.size() - pos_ : 0; }
  /// The fewest bytes one value of type `t` can take: its size in binary, one character (and
  /// a separator, not counted) in ASCII.
  size_t MinBytes(Type t) const { return ascii_ ? 1 : static_cast<size_t>(TypeSize(t)); }

  /// A list count: a whole number in [0, what the rest of the body can hold].
  long ReadCount(Type count_type, Type item_type) {
    const double n = Read(count_type);
    if (!(n >= 0) || n != std::floor(n) ||
        n > static_cast<double>(Remaining() / MinBytes(item_type))) {
      throw InputError(path_ + ": PLY list count " + std::to_string(n) +
                       " is negative, not whole or more than the file holds (truncated?)");
    }
    return static_cast<long>(n);
  }

  double Read(Type t) {
    if (ascii_) return ReadAscii();
    int n = TypeSize(t);
    if (pos_ + n > bytes_.size()) throw InputError(path_ + ": PLY data is truncated");
    const char* p = bytes_.data() + pos_;
    pos_ += n;
    switch (t) {
      case Type::kChar: { int8_t v; std::memcpy(&v, p, 1); return v; }
      case Type::kUChar: { uint8_t v; std::memcpy(&v, p, 1); return v; }
      case Type::kShort: { int16_t v; std::memcpy(&v, p, 2); return v; }
      case Type::kUShort: { uint16_t v; std::memcpy(&v, p, 2); return v; }
      case Type::kInt: { int32_t v; std::memcpy(&v, p, 4); return v; }
      case Type::kUInt: { uint32_t v; std::memcpy(&v, p, 4); return v; }
      case Type::kFloat: { float v; std::memcpy(&v, p, 4); return v; }
      case Type::kDouble: { double v; std::memcpy(&v, p, 8); return v; }
    }
    return 0;
  }

 private:
  double ReadAscii() {
    while (pos_ < bytes_.size() && std::isspace(static_cast<unsigned char>(bytes_[pos_]))) ++pos_;
    if (pos_ >= bytes_.size()) throw InputError(path_ + ": PLY data is truncated");
    const char* start = bytes_.c_str() + pos_;
    char* end = nullptr;
    double v = std::strtod(start, &end);
    if (end == start) {
      throw InputError(path_ + ": PLY value '" + std::string(start, std::min<size_t>(12, bytes_.size() - pos_)) +
                       "' is not a number");
    }
    pos_ += static_cast<size_t>(end - start);
    return v;
  }

  const std::string& bytes_;
  size_t pos_;
  bool ascii_;
  const std::string& path_;
};

// A face's vertex index; a value no int can hold is out of range whatever the vertex count.
int ToIndex(double v, const std::string& path) {
  if (!(v >= -1e9 && v <= 1e9)) {
    throw InputError(path + ": PLY face index " + std::to_string(v) + " out of range");
  }
  return static_cast<int>(v);
}

// The header: its elements and properties, the format, where the body starts.
struct Header {
  bool ascii = false;
  std::vector<Element> elements;
  size_t body = 0;  ///< offset of the body's first byte
};

Header ParseHeader(const std::string& bytes, const std::string& path) {
  std::istringstream header(bytes);
  std::string line;
  if (!std::getline(header, line) || line.substr(0, 3) != "ply") {
    throw InputError(path + ": not a PLY file (missing 'ply' magic)");
  }
  Header h;
  bool have_format = false, have_end = false;
  while (std::getline(header, line)) {
    if (!line.empty() && line.back() == '\r') line.pop_back();
    std::istringstream ls(line);
    std::string key;
    ls >> key;
    if (key == "format") {
      std::string f;
      ls >> f;
      if (f == "ascii") h.ascii = true;
      else if (f != "binary_little_endian")
        throw InputError(path + ": unsupported PLY format '" + f + "'");
      have_format = true;
    } else if (key == "element") {
      Element e;
      ls >> e.name >> e.count;
      if (!ls || e.count < 0) throw InputError(path + ": malformed PLY element line '" + line + "'");
      h.elements.push_back(e);
    } else if (key == "property") {
      if (h.elements.empty()) throw InputError(path + ": PLY property before any element");
      Property p;
      std::string t;
      ls >> t;
      if (t == "list") {
        std::string ct, it;
        ls >> ct >> it >> p.name;
        p.is_list = true;
        p.count_type = ParseType(ct, path);
        p.type = ParseType(it, path);
      } else {
        p.type = ParseType(t, path);
        ls >> p.name;
      }
      h.elements.back().props.push_back(p);
    } else if (key == "end_header") {
      have_end = true;
      break;
    }
  }
  if (!have_format || !have_end) throw InputError(path + ": PLY header is incomplete");
  // a header that ends the file leaves tellg at -1: the body is empty
  const std::streamoff at = header.tellg();
  h.body = at < 0 ? bytes.size() : static_cast<size_t>(at);
  return h;
}

// Every element's rows must fit in the body before anything is allocated for them.
void CheckRowsFit(const std::vector<Element>& elements, const BodyReader& reader,
                  const std::string& path) {
  size_t need = 0;
  for (const Element& e : elements) {
    size_t row = 0;
    for (const Property& p : e.props) row += reader.MinBytes(p.is_list ? p.count_type : p.type);
    const size_t cap = reader.Remaining() / std::max<size_t>(row, 1);
    if (static_cast<unsigned long>(e.count) > cap || need > reader.Remaining() - e.count * row) {
      throw InputError(path + ": PLY data is truncated: element " + e.name + " claims " +
                       std::to_string(e.count) + " rows, more than the file's " +
                       std::to_string(reader.Remaining()) + " bytes of data hold");
    }
    need += e.count * row;
  }
}

// The vertex element's x, y, z into out->vertices (other properties read and dropped).
void ReadVertices(const Element& e, BodyReader* reader, const std::string& path, PlyData* out) {
  int ix = -1, iy = -1, iz = -1;
  for (size_t k = 0; k < e.props.size(); ++k) {
    if (e.props[k].name == "x") ix = static_cast<int>(k);
    if (e.props[k].name == "y") iy = static_cast<int>(k);
    if (e.props[k].name == "z") iz = static_cast<int>(k);
  }
  if (ix < 0 || iy < 0 || iz < 0) throw InputError(path + ": PLY vertices lack x, y or z");
  if (e.props[ix].is_list || e.props[iy].is_list || e.props[iz].is_list) {
    throw InputError(path + ": PLY vertex x, y and z must not be lists");
  }
  out->vertices.resize(e.count, 3);
  for (long r = 0; r < e.count; ++r) {
    for (size_t k = 0; k < e.props.size(); ++k) {
      const Property& p = e.props[k];
      if (p.is_list) {
        long n = reader->ReadCount(p.count_type, p.type);
        for (long q = 0; q < n; ++q) reader->Read(p.type);
        continue;
      }
      double v = reader->Read(p.type);
      if (static_cast<int>(k) == ix) out->vertices(r, 0) = static_cast<float>(v);
      if (static_cast<int>(k) == iy) out->vertices(r, 1) = static_cast<float>(v);
      if (static_cast<int>(k) == iz) out->vertices(r, 2) = static_cast<float>(v);
    }
  }
}

// Any other element; a face element's vertex_indices (or vertex_index) lists are fanned into
// triangles in out->faces.
void ReadOtherElement(const Element& e, BodyReader* reader, const std::string& path,
                      PlyData* out) {
  for (long r = 0; r < e.count; ++r) {
    for (const Property& p : e.props) {
      if (!p.is_list) {
        reader->Read(p.type);
        continue;
      }
      long n = reader->ReadCount(p.count_type, p.type);
      std::vector<int> idx(n);
      for (long q = 0; q < n; ++q) idx[q] = ToIndex(reader->Read(p.type), path);
      if (e.name == "face" && (p.name == "vertex_indices" || p.name == "vertex_index")) {
        for (long q = 1; q + 1 < n; ++q) out->faces.push_back({idx[0], idx[q], idx[q + 1]});
      }
    }
  }
}

}  // namespace

PlyData ReadPly(const std::string& path) {
  const std::string bytes = ReadInputFile(path, kMaxPlyBytes, "PLY file");
  const Header h = ParseHeader(bytes, path);
  PlyData out;
  BodyReader reader(bytes, h.body, h.ascii, path);
  CheckRowsFit(h.elements, reader, path);
  bool have_vertices = false;
  for (const Element& e : h.elements) {
    if (e.name == "vertex") {
      ReadVertices(e, &reader, path, &out);
      have_vertices = true;
    } else {
      ReadOtherElement(e, &reader, path, &out);
    }
  }
  if (!have_vertices) throw InputError(path + ": PLY file has no vertex element");
  for (const auto& f : out.faces) {
    for (int v : f) {
      if (v < 0 || v >= out.vertices.rows()) {
        throw InputError(path + ": PLY face index " + std::to_string(v) + " out of range");
      }
    }
  }
  return out;
}

void WritePly(const std::string& path, const PlyData& data, PlyFormat format) {
  std::ostringstream s;
  bool ascii = format == PlyFormat::kAscii;
  s << "ply\nformat " << (ascii ? "ascii" : "binary_little_endian") << " 1.0\n"
    << "comment refold " << REFOLD_VERSION << "\n"
    << "element vertex " << data.vertices.rows() << "\n"
    << "property float x\nproperty float y\nproperty float z\n";
  if (!data.faces.empty()) {
    s << "element face " << data.faces.size() << "\nproperty list uchar int vertex_indices\n";
  }
  s << "end_header\n";
  if (ascii) {
    s.precision(9);
    for (int r = 0; r < data.vertices.rows(); ++r) {
      s << data.vertices(r, 0) << " " << data.vertices(r, 1) << " " << data.vertices(r, 2) << "\n";
    }
    for (const auto& f : data.faces) s << "3 " << f[0] << " " << f[1] << " " << f[2] << "\n";
  } else {
    for (int r = 0; r < data.vertices.rows(); ++r) {
      for (int c = 0; c < 3; ++c) {
        float v = data.vertices(r, c);
        s.write(reinterpret_cast<const char*>(&v), 4);
      }
    }
    for (const auto& f : data.faces) {
      uint8_t n = 3;
      s.write(reinterpret_cast<const char*>(&n), 1);
      for (int v : f) {
        int32_t x = v;
        s.write(reinterpret_cast<const char*>(&x), 4);
      }
    }
  }
  AtomicWriteString(path, s.str());
}

Points ReadGridMeshPly(const std::string& path) {
  PlyData d = ReadPly(path);
  CheckGridMesh(d.vertices, path);
  return d.vertices;
}

void WriteGridMeshPly(const std::string& path, const Points& mesh, PlyFormat format) {
  CheckGridMesh(mesh, "mesh to write to " + path);
  WritePly(path, PlyData{mesh, GridFaces()}, format);
}

Points ReadPointCloudPly(const std::string& path) {
  PlyData d = ReadPly(path);
  CheckFinite(d.vertices, path);
  return d.vertices;
}

}  // namespace refold
