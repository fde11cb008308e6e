#pragma once
// Walls: analytic shapes and triangle meshes, each with a material and a motion. Wall-particle contacts
// use the same contact law as particle pairs with R* = r_i, m* = m_i (physics.md).
//
// Shapes are defined in their body frame; a Motion maps body to world at time t. A particle is tested
// against the shape in the body frame, and the wall's velocity at the contact point (rotation and
// translation) enters the relative velocity.
#include <array>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <string>
#include <variant>
#include <vector>

#include "stockline/dem/material.hpp"
#include "stockline/dem/vec3.hpp"

namespace stockline::dem {

using WallId = std::uint32_t;

// Infinite plane through `point` with unit `normal`; particles live on the +normal side (one-sided, so
// even a deep overlap is pushed back the right way).
struct PlaneWall {
  Vec3 point;
  Vec3 normal{0, 0, 1};
};

// Finite flat disk (two-sided), e.g. a heap base with a free edge: contacts with the face and the rim.
struct DiskWall {
  Vec3 center;
  Vec3 normal{0, 0, 1};
  double radius = 0.0;  // m
};

// Lateral surface of a cone frustum about the axis from `base` along unit `axis`, radius `radius0` at the
// base and `radius1` at distance `length` (a cylinder when equal). Open ends; the rims are edges that
// particles can touch. `inside`: particles are held inside (hopper, funnel, tube); else outside.
struct FrustumWall {
  Vec3 base;
  Vec3 axis{0, 0, 1};
  double length = 0.0;   // m
  double radius0 = 0.0;  // m
  double radius1 = 0.0;  // m
  bool inside = true;
};

// Triangle mesh (body frame). Vertices are welded on load so that faces, edges and vertices shared by
// several triangles are recognised: a particle touching an edge or vertex gets one contact, and none from
// an edge or vertex that belongs to a face it already touches.
struct TriangleMesh {
  std::vector<Vec3> vertices;  // m
  std::vector<std::array<std::uint32_t, 3>> triangles;
  std::string name;
  // Add a triangle by corner positions (vertices within `weld_tol` of an existing one are merged).
  void add_triangle(const Vec3& a, const Vec3& b, const Vec3& c, double weld_tol = 1e-9);
  void transform(const Mat3& rot, const Vec3& shift, double scale = 1.0);  // x -> rot * (scale x) + shift
};

// Read an STL file, ASCII or binary (detected from the content, not the extension). `scale` converts the
// file's units to m (e.g. 1e-3 for a file in mm). Throws core::InputError naming the file on bad input.
TriangleMesh read_stl(const std::filesystem::path& file, double scale = 1.0, double weld_tol_m = 1e-9);
// Write a binary STL (for tests and for viewing a generated chute).
void write_stl(const std::filesystem::path& file, const TriangleMesh& mesh);

// How a wall moves. Rotation and translation start at `start_s` (before it the wall is at rest); the pose
// when a motion is set is kept, so motions can be changed during a run without jumps.
struct Motion {
  enum class Kind { kFixed, kRotation, kTranslation };
  Kind kind = Kind::kFixed;
  Vec3 point;          // a point on the rotation axis (world frame at the time the motion is set), m
  Vec3 axis{0, 0, 1};  // rotation axis (unit), right-handed
  double omega_rad_per_s = 0.0;  // angular speed, rad/s
  Vec3 velocity;                 // translation velocity, m/s
  double start_s = 0.0;          // motion starts at this time, s
  static Motion fixed() { return {}; }
  static Motion rotation(const Vec3& point, const Vec3& axis, double omega_rad_per_s, double start_s = 0.0);
  static Motion translation(const Vec3& velocity, double start_s = 0.0);
};

using WallShape = std::variant<PlaneWall, DiskWall, FrustumWall, std::shared_ptr<const TriangleMesh>>;

struct WallSpec {
  WallShape shape;
  Motion motion;
  MaterialId material = 0;
  std::string name;
};

// Pose of a wall: world = rot * body + shift.
struct Pose {
  Mat3 rot;
  Vec3 shift;
  Vec3 to_world(const Vec3& b) const { return rot * b + shift; }
  Vec3 to_body(const Vec3& w) const { return rot.transposed() * (w - shift); }
};

}  // namespace stockline::dem
