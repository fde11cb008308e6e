// Walls at run time (docs/dem-engine.md, "Walls"): set-up, the pose and velocity of each wall at time t,
// enabling and disabling. Their contact geometry is in wall_geometry.hpp, their contacts in the force
// kernel.
#include <algorithm>

#include "engine.hpp"
#include "stockline/core/errors.hpp"

namespace stockline::dem {

using detail::WallRuntime;

void Simulation::Impl::update_walls(double t) {
  for (auto& w : walls) {
    const Motion& m = w.spec.motion;
    const double tau = std::max(0.0, t - std::max(w.t_set, m.start_s));
    w.moving = false;
    w.omega = {};
    w.velocity = {};
    w.axis_point = m.point;
    switch (m.kind) {
      case Motion::Kind::kFixed:
        w.pose = w.base;
        break;
      case Motion::Kind::kRotation: {
        const Mat3 r = Mat3::rotation(m.axis, m.omega_rad_per_s * tau);
        w.pose.rot = r * w.base.rot;
        w.pose.shift = r * (w.base.shift - m.point) + m.point;
        if (t >= m.start_s) {
          w.omega = m.axis * m.omega_rad_per_s;
          w.moving = m.omega_rad_per_s != 0.0;
        }
        break;
      }
      case Motion::Kind::kTranslation:
        w.pose.rot = w.base.rot;
        w.pose.shift = w.base.shift + m.velocity * tau;
        if (t >= m.start_s) {
          w.velocity = m.velocity;
          w.moving = norm2(m.velocity) > 0.0;
        }
        break;
    }
    w.rot_t = w.pose.rot.transposed();
    w.identity = w.pose.rot.m[0][0] == 1.0 && w.pose.rot.m[1][1] == 1.0 && w.pose.rot.m[2][2] == 1.0 &&
                 w.pose.rot.m[0][1] == 0.0 && w.pose.rot.m[0][2] == 0.0 && w.pose.rot.m[1][0] == 0.0 &&
                 w.pose.rot.m[1][2] == 0.0 && w.pose.rot.m[2][0] == 0.0 && w.pose.rot.m[2][1] == 0.0 &&
                 w.pose.shift == Vec3{};
    if (w.enabled && w.moving) health.input_since_check = true;
  }
}

void Simulation::Impl::cover_radius(double r) {
  for (auto& w : walls)
    if (w.accel && w.accel->inflate() < r)
      w.accel = std::make_shared<detail::MeshAccel>(
          std::get<std::shared_ptr<const TriangleMesh>>(w.spec.shape), r * 1.05);
}

WallId Simulation::add_wall(const WallSpec& spec) {
  WallRuntime w;
  w.spec = spec;
  if (spec.material >= impl_->materials.size())
    throw core::InputError("add_wall '" + spec.name + "': unknown material");
  std::visit([&](auto& shape) { detail::prepare_shape(shape, spec.name); }, w.spec.shape);
  if (const auto* mesh = std::get_if<std::shared_ptr<const TriangleMesh>>(&w.spec.shape)) {
    double rmax = 0.0;
    for (double r : impl_->p.radius) rmax = std::max(rmax, r);
    for (const auto& s : impl_->sources) rmax = std::max(rmax, s.spec.sizes.max_radius());
    if (rmax <= 0.0) rmax = 0.01;
    w.accel = std::make_shared<detail::MeshAccel>(*mesh, rmax * 1.05);
  }
  w.t_set = impl_->time;
  impl_->walls.push_back(std::move(w));
  impl_->update_walls(impl_->time);
  impl_->last.valid = false;
  return static_cast<WallId>(impl_->walls.size() - 1);
}

void Simulation::set_wall_motion(WallId id, const Motion& m) {
  auto& w = impl_->walls.at(id);
  impl_->update_walls(impl_->time);
  w.base = w.pose;
  w.t_set = impl_->time;
  w.spec.motion = m;
  if (m.kind == Motion::Kind::kRotation) w.spec.motion.axis = normalized(m.axis);
  impl_->update_walls(impl_->time);
  impl_->health.input_since_check = true;
}

void Simulation::set_wall_enabled(WallId id, bool enabled) {
  impl_->walls.at(id).enabled = enabled;
  impl_->last.valid = false;
  impl_->health.input_since_check = true;
}

std::size_t Simulation::wall_count() const { return impl_->walls.size(); }
Pose Simulation::wall_pose(WallId id) const { return impl_->walls.at(id).pose; }

}  // namespace stockline::dem
