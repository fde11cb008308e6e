#include "snapshots.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <limits>
#include <numbers>

namespace stockline::dem::scenes {
namespace {
core::Provenance& provenance_ref() {
  static core::Provenance p;
  return p;
}
}  // namespace
void set_snapshot_provenance(const core::Provenance& p) { provenance_ref() = p; }
}  // namespace stockline::dem::scenes

namespace stockline::dem::scenes::detail {

namespace {

// Two unit vectors completing `axis` to a right-handed frame.
void frame_of(const Vec3& axis, Vec3& u, Vec3& v) {
  const Vec3 a = normalized(axis);
  const Vec3 t = std::abs(a.z) < 0.9 ? Vec3{0, 0, 1} : Vec3{1, 0, 0};
  u = normalized(cross(t, a));
  v = cross(a, u);
  // For a vertical axis, u along +x so that azimuth 0 is the scenes' sector edge.
  if (std::abs(a.z) >= 0.9) {
    u = normalized(Vec3{1, 0, 0} - a * a.x);
    v = cross(a, u);
  }
}

std::string group_name(const std::string& name) {
  std::string g = name.empty() ? std::string("wall") : name;
  for (char& c : g)
    if (c == ' ' || c == '/' || c == '.') c = '_';
  return g;
}

}  // namespace

TriangleMesh mesh_of(const WallShape& shape, double extent_m, double span_rad, int segments) {
  TriangleMesh m;
  const double tau = 2.0 * std::numbers::pi;
  const double span = std::clamp(span_rad, 1e-6, tau);
  const int n = std::max(3, static_cast<int>(std::ceil(segments * span / tau)));
  if (const auto* p = std::get_if<PlaneWall>(&shape)) {
    Vec3 u, v;
    frame_of(p->normal, u, v);
    const Vec3 c = p->point, a = u * extent_m, b = v * extent_m;
    m.add_triangle(c - a - b, c + a - b, c + a + b);
    m.add_triangle(c - a - b, c + a + b, c - a + b);
    m.name = "plane";
  } else if (const auto* d = std::get_if<DiskWall>(&shape)) {
    Vec3 u, v;
    frame_of(d->normal, u, v);
    for (int k = 0; k < n; ++k) {
      const double a0 = span * k / n, a1 = span * (k + 1) / n;
      m.add_triangle(d->center, d->center + (u * std::cos(a0) + v * std::sin(a0)) * d->radius,
                     d->center + (u * std::cos(a1) + v * std::sin(a1)) * d->radius);
    }
    m.name = "disk";
  } else if (const auto* f = std::get_if<FrustumWall>(&shape)) {
    Vec3 u, v;
    frame_of(f->axis, u, v);
    const Vec3 top = f->base + normalized(f->axis) * f->length;
    for (int k = 0; k < n; ++k) {
      const double a0 = span * k / n, a1 = span * (k + 1) / n;
      const Vec3 e0 = u * std::cos(a0) + v * std::sin(a0), e1 = u * std::cos(a1) + v * std::sin(a1);
      const Vec3 p00 = f->base + e0 * f->radius0, p01 = f->base + e1 * f->radius0;
      const Vec3 p10 = top + e0 * f->radius1, p11 = top + e1 * f->radius1;
      m.add_triangle(p00, p01, p11);
      m.add_triangle(p00, p11, p10);
    }
    m.name = "frustum";
  } else if (const auto* t = std::get_if<std::shared_ptr<const TriangleMesh>>(&shape)) {
    if (*t) m = **t;
  }
  return m;
}

SnapshotSeries::SnapshotSeries(std::filesystem::path base, const RunControl& run) : base_(std::move(base)) {
  stages_ = run.snapshots > 0;
  every_steps_ = run.snapshot_every_steps;
  every_s_ = run.snapshot_every_s;
  next_s_ = every_s_;
}

void SnapshotSeries::add_wall(WallId id, const WallSpec& spec, double extent_m, double span_rad) {
  if (!enabled()) return;
  bodies_.push_back({spec.name, mesh_of(spec.shape, extent_m, span_rad),
                     [id](const Simulation& s) { return s.wall_pose(id); }});
}

void SnapshotSeries::add_mesh(const std::string& name, TriangleMesh body,
                              std::function<Pose(const Simulation&)> pose) {
  if (!enabled()) return;
  bodies_.push_back({name, std::move(body), std::move(pose)});
}

void SnapshotSeries::begin_circle(int circle, ParticleId first_id) {
  if (!enabled()) return;
  circle_first_.resize(static_cast<std::size_t>(std::max(circle, 1)), first_id);
  circle_first_[static_cast<std::size_t>(circle - 1)] = first_id;
}

void SnapshotSeries::observe(const Simulation& sim) {
  if (!timed()) return;
  bool due = false;
  if (every_steps_ > 0 && sim.step_count() % every_steps_ == 0) due = true;
  if (every_s_ > 0 && sim.time() >= next_s_ - 0.5 * sim.dt()) {
    due = true;
    while (next_s_ <= sim.time() + 0.5 * sim.dt()) next_s_ += every_s_;
  }
  if (!due) return;
  char label[32];
  std::snprintf(label, sizeof label, "series_%05d", timed_count_++);
  write_now(sim, label);
}

void SnapshotSeries::write(const Simulation& sim, const std::string& label) {
  if (stages_) write_now(sim, label);
}

void SnapshotSeries::write_now(const Simulation& sim, const std::string& label) {
  if (!enabled()) return;
  const ParticleStore& p = sim.particles();
  const std::size_t n = p.size();
  char num[24];
  std::snprintf(num, sizeof num, "_%03zu.h5", entries_.size());
  const std::filesystem::path file = base_.string() + num;
  std::vector<double> pos(3 * n), vel(3 * n), speed(n);
  std::vector<std::int64_t> ids(n);
  for (std::size_t k = 0; k < n; ++k) {
    pos[3 * k] = p.x[k].x, pos[3 * k + 1] = p.x[k].y, pos[3 * k + 2] = p.x[k].z;
    vel[3 * k] = p.v[k].x, vel[3 * k + 1] = p.v[k].y, vel[3 * k + 2] = p.v[k].z;
    speed[k] = norm(p.v[k]);
    ids[k] = static_cast<std::int64_t>(p.id[k]);
  }
  core::H5Writer w(file);
  const core::Provenance& prov = provenance_ref();
  if (!prov.command.empty() || !prov.config_text.empty()) w.provenance(prov);
  w.attr("/", "kind", std::string("snapshot"));
  w.attr("/", "time_s", sim.time());
  w.attr("/", "step", static_cast<std::int64_t>(sim.step_count()));
  w.attr("/", "label", label);
  w.write("/position", pos, "m", "particle centres (N x 3)", {n, 3});
  w.write("/velocity", vel, "m/s", "particle velocities (N x 3)", {n, 3});
  w.write("/speed", speed, "m/s", "particle speed |v|");
  w.write("/radius", p.radius, "m", "particle radii");
  w.write("/mass", p.mass, "kg", "particle masses");
  w.write("/id", ids, "1", "stable particle ids");
  // The XDMF polyvertex topology's connectivity: ParaView's Xdmf3 reader makes no vertex cells without it.
  std::vector<std::int64_t> vertex(n);
  for (std::size_t k = 0; k < n; ++k) vertex[k] = static_cast<std::int64_t>(k);
  w.write("/topology", vertex, "1", "point index of each vertex cell (0 .. N-1; the XDMF topology)");
  if (!circle_first_.empty()) {
    std::vector<std::int64_t> circle(n, 0);
    for (std::size_t k = 0; k < n; ++k) {
      const auto it = std::upper_bound(circle_first_.begin(), circle_first_.end(), p.id[k]);
      circle[k] = static_cast<std::int64_t>(it - circle_first_.begin());
    }
    w.write("/circle", circle, "1", "circle that charged the particle (1-based; 0: before the first circle)");
  }
  Entry e{file.filename().string(), sim.time(), n, label, {}};
  for (const Body& b : bodies_) {
    const Pose pose = b.pose(sim);
    const std::string g = "/walls/" + group_name(b.name);
    std::vector<double> xyz(3 * b.mesh.vertices.size());
    for (std::size_t k = 0; k < b.mesh.vertices.size(); ++k) {
      const Vec3 q = pose.to_world(b.mesh.vertices[k]);
      xyz[3 * k] = q.x, xyz[3 * k + 1] = q.y, xyz[3 * k + 2] = q.z;
    }
    std::vector<std::int64_t> tri(3 * b.mesh.triangles.size());
    for (std::size_t k = 0; k < b.mesh.triangles.size(); ++k)
      for (int j = 0; j < 3; ++j) tri[3 * k + j] = b.mesh.triangles[k][j];
    w.write(g + "/vertices", xyz, "m", "mesh vertices in the world frame at this time (V x 3)",
            {b.mesh.vertices.size(), 3});
    w.write(g + "/triangles", tri, "1", "vertex indices of each triangle (T x 3, 0-based)",
            {b.mesh.triangles.size(), 3});
    std::vector<double> rot(9);
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) rot[3 * i + j] = pose.rot.m[i][j];
    w.write(g + "/rotation", rot, "1", "pose: world = rotation * body + shift (3 x 3, row-major)", {3, 3});
    w.write(g + "/shift", std::vector<double>{pose.shift.x, pose.shift.y, pose.shift.z}, "m", "pose shift");
    w.attr(g, "name", b.name);
    e.mesh_sizes.emplace_back(b.mesh.vertices.size(), b.mesh.triangles.size());
  }
  w.commit();
  entries_.push_back(std::move(e));
  files_.push_back(file);
  write_xdmf();
}

void SnapshotSeries::write_xdmf() const {
  const std::filesystem::path xf = base_.string() + ".xdmf";
  const std::filesystem::path tmp = xf.string() + ".tmp";
  {
    std::ofstream o(tmp);
    o.precision(17);
    auto item = [&](std::size_t rows, int cols, const char* type, const std::string& ref) {
      o << "<DataItem Dimensions=\"" << rows;
      if (cols > 1) o << " " << cols;
      o << "\" NumberType=\"" << type << "\" Precision=\"8\" Format=\"HDF\">" << ref << "</DataItem>";
    };
    auto attribute = [&](const Entry& e, const char* name, const char* type, int cols, const char* num,
                         const char* path) {
      o << "     <Attribute Name=\"" << name << "\" AttributeType=\"" << type << "\" Center=\"Node\">";
      item(e.n, cols, num, e.file + ":" + path);
      o << "</Attribute>\n";
    };
    o << "<?xml version=\"1.0\" ?>\n<Xdmf Version=\"3.0\">\n <Domain>\n"
      << "  <Grid Name=\"stockline\" GridType=\"Collection\" CollectionType=\"Temporal\">\n";
    for (const auto& e : entries_) {
      o << "   <Grid Name=\"" << e.label << "\" GridType=\"Collection\" CollectionType=\"Spatial\">\n"
        << "    <Time Value=\"" << e.time << "\"/>\n"
        << "    <Grid Name=\"particles\" GridType=\"Uniform\">\n"
        << "     <Topology TopologyType=\"Polyvertex\" NumberOfElements=\"" << e.n
        << "\" NodesPerElement=\"1\">";
      item(e.n, 1, "Int", e.file + ":/topology");
      o << "</Topology>\n"
        << "     <Geometry GeometryType=\"XYZ\">";
      item(e.n, 3, "Float", e.file + ":/position");
      o << "</Geometry>\n";
      attribute(e, "radius", "Scalar", 1, "Float", "/radius");
      attribute(e, "velocity", "Vector", 3, "Float", "/velocity");
      attribute(e, "speed", "Scalar", 1, "Float", "/speed");
      attribute(e, "mass", "Scalar", 1, "Float", "/mass");
      attribute(e, "id", "Scalar", 1, "Int", "/id");
      if (!circle_first_.empty()) attribute(e, "circle", "Scalar", 1, "Int", "/circle");
      o << "    </Grid>\n";
      for (std::size_t b = 0; b < e.mesh_sizes.size() && b < bodies_.size(); ++b) {
        const std::string g = "/walls/" + group_name(bodies_[b].name);
        const auto [nv, nt] = e.mesh_sizes[b];
        o << "    <Grid Name=\"" << group_name(bodies_[b].name) << "\" GridType=\"Uniform\">\n"
          << "     <Topology TopologyType=\"Triangle\" NumberOfElements=\"" << nt << "\">";
        item(nt, 3, "Int", e.file + ":" + g + "/triangles");
        o << "</Topology>\n     <Geometry GeometryType=\"XYZ\">";
        item(nv, 3, "Float", e.file + ":" + g + "/vertices");
        o << "</Geometry>\n    </Grid>\n";
      }
      o << "   </Grid>\n";
    }
    o << "  </Grid>\n </Domain>\n</Xdmf>\n";
  }
  std::filesystem::rename(tmp, xf);
}

RunSummary run_observed(Simulation& sim, double until_s, double interval_s,
                        const std::function<bool(const Simulation&)>& callback, double max_wall_s,
                        SnapshotSeries* snaps) {
  if (snaps == nullptr || !snaps->timed()) return sim.run(until_s, interval_s, callback, max_wall_s);
  sim.initialise();
  // sim.run calls its callback at the first step at or after each multiple of interval_s from the start:
  // the same schedule, kept here, while the run itself calls back after every step.
  double next = interval_s > 0.0 ? sim.time() + interval_s : std::numeric_limits<double>::infinity();
  double last = -1.0;  // time of the last scheduled callback
  auto every_step = [&](const Simulation& s) {
    snaps->observe(s);
    if (s.time() < next - 0.5 * s.dt()) return true;
    next += interval_s;
    last = s.time();
    return !callback || callback(s);
  };
  RunSummary r = sim.run(until_s, sim.dt(), every_step, max_wall_s);
  // And, like sim.run, once more at the end when the last step was not a scheduled one.
  if (!r.stopped_by_callback && callback && interval_s > 0.0 && last != sim.time() && r.ok()) callback(sim);
  return r;
}

}  // namespace stockline::dem::scenes::detail
