#include "stockline/dem/walls.hpp"

#include <cmath>
#include <cstring>
#include <fstream>
#include <map>
#include <sstream>
#include <tuple>

#include "stockline/core/errors.hpp"

namespace stockline::dem {

void TriangleMesh::add_triangle(const Vec3& a, const Vec3& b, const Vec3& c, double weld_tol) {
  auto find_or_add = [&](const Vec3& p) -> std::uint32_t {
    for (std::size_t k = vertices.size(); k-- > 0;) {  // recent vertices first (STL neighbours are local)
      if (norm2(vertices[k] - p) <= weld_tol * weld_tol) return static_cast<std::uint32_t>(k);
      if (vertices.size() - k > 4096) break;
    }
    vertices.push_back(p);
    return static_cast<std::uint32_t>(vertices.size() - 1);
  };
  triangles.push_back({find_or_add(a), find_or_add(b), find_or_add(c)});
}

void TriangleMesh::transform(const Mat3& rot, const Vec3& shift, double scale) {
  for (Vec3& v : vertices) v = rot * (v * scale) + shift;
}

namespace {
// Exact welding for meshes read from files: identical coordinates are the same vertex; the tolerance is
// applied on a grid of cells of size weld_tol (a vertex is compared with its own and neighbouring cells).
class Welder {
 public:
  Welder(TriangleMesh& m, double tol) : mesh_(m), tol_(tol > 0 ? tol : 1e-12) {}
  std::uint32_t index(const Vec3& p) {
    const auto key = cell(p);
    for (int dx = -1; dx <= 1; ++dx)
      for (int dy = -1; dy <= 1; ++dy)
        for (int dz = -1; dz <= 1; ++dz) {
          auto it = map_.find({std::get<0>(key) + dx, std::get<1>(key) + dy, std::get<2>(key) + dz});
          if (it == map_.end()) continue;
          for (std::uint32_t k : it->second)
            if (norm2(mesh_.vertices[k] - p) <= tol_ * tol_) return k;
        }
    mesh_.vertices.push_back(p);
    const auto k = static_cast<std::uint32_t>(mesh_.vertices.size() - 1);
    map_[key].push_back(k);
    return k;
  }

 private:
  using Key = std::tuple<long long, long long, long long>;
  Key cell(const Vec3& p) const {
    return {static_cast<long long>(std::floor(p.x / tol_)), static_cast<long long>(std::floor(p.y / tol_)),
            static_cast<long long>(std::floor(p.z / tol_))};
  }
  TriangleMesh& mesh_;
  double tol_;
  std::map<Key, std::vector<std::uint32_t>> map_;
};
}  // namespace

TriangleMesh read_stl(const std::filesystem::path& file, double scale, double weld_tol_m) {
  std::ifstream in(file, std::ios::binary);
  if (!in) throw core::InputError(file.string() + ": cannot open STL file");
  std::string data((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  TriangleMesh mesh;
  mesh.name = file.filename().string();
  Welder weld(mesh, weld_tol_m);
  auto add = [&](Vec3 a, Vec3 b, Vec3 c) {
    a *= scale;
    b *= scale;
    c *= scale;
    if (norm2(cross(b - a, c - a)) == 0.0) return;  // degenerate facet: no area, no contact
    mesh.triangles.push_back({weld.index(a), weld.index(b), weld.index(c)});
  };
  bool binary = false;
  if (data.size() >= 84) {
    std::uint32_t n = 0;
    std::memcpy(&n, data.data() + 80, 4);
    if (data.size() == 84 + 50ull * n) binary = true;
  }
  if (binary) {
    std::uint32_t n = 0;
    std::memcpy(&n, data.data() + 80, 4);
    for (std::uint32_t k = 0; k < n; ++k) {
      const char* p = data.data() + 84 + 50ull * k + 12;  // skip the facet normal
      float c[9];
      std::memcpy(c, p, sizeof c);
      add({c[0], c[1], c[2]}, {c[3], c[4], c[5]}, {c[6], c[7], c[8]});
    }
  } else {
    std::istringstream s(data);
    std::string word;
    s >> word;
    if (word != "solid")
      throw core::InputError(
          file.string() +
          ": neither a binary STL (size does not match the facet count) nor an ASCII STL (no 'solid')");
    std::vector<Vec3> corners;
    int line_vertices = 0;
    while (s >> word) {
      if (word == "vertex") {
        Vec3 v;
        if (!(s >> v.x >> v.y >> v.z))
          throw core::InputError(file.string() + ": bad vertex line in ASCII STL");
        corners.push_back(v);
        ++line_vertices;
      } else if (word == "endfacet") {
        if (corners.size() != 3)
          throw core::InputError(file.string() + ": facet with " + std::to_string(corners.size()) +
                                 " vertices (expected 3)");
        add(corners[0], corners[1], corners[2]);
        corners.clear();
      }
    }
    (void)line_vertices;
  }
  if (mesh.triangles.empty()) throw core::InputError(file.string() + ": STL file has no facets");
  return mesh;
}

void write_stl(const std::filesystem::path& file, const TriangleMesh& mesh) {
  std::ofstream out(file, std::ios::binary);
  if (!out) throw core::InputError(file.string() + ": cannot write STL file");
  char header[80] = {};
  std::snprintf(header, sizeof header, "stockline mesh %s", mesh.name.c_str());
  out.write(header, 80);
  const auto n = static_cast<std::uint32_t>(mesh.triangles.size());
  out.write(reinterpret_cast<const char*>(&n), 4);
  for (const auto& t : mesh.triangles) {
    const Vec3 &a = mesh.vertices[t[0]], &b = mesh.vertices[t[1]], &c = mesh.vertices[t[2]];
    const Vec3 nn = normalized(cross(b - a, c - a));
    float f[12] = {float(nn.x), float(nn.y), float(nn.z), float(a.x), float(a.y), float(a.z),
                   float(b.x),  float(b.y),  float(b.z),  float(c.x), float(c.y), float(c.z)};
    out.write(reinterpret_cast<const char*>(f), sizeof f);
    const std::uint16_t attr = 0;
    out.write(reinterpret_cast<const char*>(&attr), 2);
  }
}

Motion Motion::rotation(const Vec3& point, const Vec3& axis, double omega, double start) {
  Motion m;
  m.kind = Kind::kRotation;
  m.point = point;
  m.axis = normalized(axis);
  m.omega_rad_per_s = omega;
  m.start_s = start;
  return m;
}

Motion Motion::translation(const Vec3& velocity, double start) {
  Motion m;
  m.kind = Kind::kTranslation;
  m.velocity = velocity;
  m.start_s = start;
  return m;
}

}  // namespace stockline::dem
