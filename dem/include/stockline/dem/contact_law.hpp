#pragma once
// Contact laws composed from compile-time policies (docs/physics.md):
//   normal:      Hertz with restitution damping and the no-attraction clamp (LIGGGHTS `limitForce on`);
//   tangential:  NoTangential | MindlinTangential (no-slip Mindlin spring with history, Coulomb limit);
//   rolling:     NoRolling | EpsdRolling (Ai et al. 2011 type C; the seed's Eq. 4-8, factor f) |
//                CdtRolling (constant directional torque, Ai et al. 2011 type A; LIGGGHTS `cdt`).
// An effect that is off is an empty policy: its state is an empty type held with [[no_unique_address]]
// (so ContactState<NoTangential, NoRolling> has no data and no history is allocated) and its code is
// removed by `if constexpr`. The engine instantiates the laws of STOCKLINE_DEM_CONTACT_LAWS and picks one
// once, when the simulation is initialised; the time loop itself contains no virtual call and no branch
// on the model.
//
// Each policy owns its history and its parameters (docs/extending.md, "A contact law"):
//   struct State;                         the per-contact history (an empty struct: none)
//   kStateDoubles, pack, unpack           its size in doubles and its flat form (checkpoints, batch lanes)
//   negate(State&)                        the same contact seen from the other particle
//   rotate(State&, rot)                   the frame rotated (rot(v) returns v rotated; periodic images)
//   kParams                               the PairParams members it reads (the engine's batch lanes)
//   apply(pp, c, in, normal, dt, state, out)   its share of force and torque, after the normal force
// The engine's history storage, checkpoints and batch lanes are written against that interface only.
//
// Twisting (torsion about n) is not resisted, as in LIGGGHTS' epsd: the n-component of the relative
// angular velocity is removed before the rolling spring sees it (docs/physics.md).
#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <string>
#include <type_traits>
#include <vector>

#include "stockline/dem/material.hpp"
#include "stockline/dem/vec3.hpp"

namespace stockline::dem {

// Scene-wide constants of a law.
struct LawConstants {
  double rolling_f = 0.0;   // EPSD factor f applied to the damping once the spring torque is fully mobilised
  bool limit_force = true;  // clamp the total normal force at zero (no attraction)
  DampingMode damping = DampingMode::kExactRestitution;  // how e maps to the damping coefficient
};

// Geometry and kinematics of one contact, built by the engine (pair or wall).
struct ContactInput {
  Vec3 n;                  // unit normal pointing from j (or the wall) to i
  double overlap = 0.0;    // d > 0, m
  double r_eff = 0.0;      // R*, m
  double m_eff = 0.0;      // m*, kg
  double inertia_r = 0.0;  // I_r of the rolling damper, kg m2 (only set for a policy with kRollingInertia)
  double arm_i = 0.0;      // distance from centre i to the contact point, m
  double arm_j = 0.0;      // distance from centre j to the contact point, m (wall: 0)
  Vec3 v_rel;              // v_i - v_j (wall: velocity of the wall at the contact point), m/s
  Vec3 w_i, w_j;           // angular velocities (wall: w_j = 0, its rotation is in v_rel), rad/s
};

struct ContactOutput {
  Vec3 force;                 // on i (j gets -force), N
  Vec3 torque_i;              // N m
  Vec3 torque_j;              // N m
  double normal_force = 0.0;  // |F_n| after the clamp, N
  double elastic_energy =
      0.0;  // stored in the contact, J: Hertz (8/15) Y* sqrt(R*) d^2.5, plus the tangential
            // spring 1/2 k_t |delta|^2 and the rolling spring 1/2 |M_k|^2 / k_r when present
};

// What the normal force leaves for the other policies.
struct NormalResult {
  double sqrt_rd = 0.0;  // sqrt(R* d), m
  double k_n = 0.0;      // current Hertz stiffness 4/3 Y* sqrt(R* d), N/m
};

// Guard for the denominators of values a select then discards (it keeps them finite); far below any
// physical value here (squared spring lengths ~1e-12 m2).
inline constexpr double kTiny = 1e-300;

using ParamList0 = std::array<double PairParams::*, 0>;

// ---- history building blocks ----
// No history: nothing stored, nothing to do.
struct NoHistory {
  struct State {};
  static constexpr int kStateDoubles = 0;
  static void pack(const State&, double*) {}
  static void unpack(const double*, State&) {}
  static void negate(State&) {}
  template <class Rot>
  static void rotate(State&, const Rot&) {}
};

// History that is one vector in the contact frame: negated with the contact, rotated with the frame.
template <class S, Vec3 S::*M>
struct VectorHistory {
  using State = S;
  static constexpr int kStateDoubles = 3;
  static void pack(const S& s, double* o) {
    const Vec3& v = s.*M;
    o[0] = v.x, o[1] = v.y, o[2] = v.z;
  }
  static void unpack(const double* i, S& s) { s.*M = {i[0], i[1], i[2]}; }
  static void negate(S& s) { s.*M = -(s.*M); }
  template <class Rot>
  static void rotate(S& s, const Rot& rot) {
    s.*M = rot(s.*M);
  }
};

// ---- normal force ----
struct HertzNormal {
  static constexpr std::array<double PairParams::*, 2> kParams{&PairParams::y_star, &PairParams::damp_c};
  [[gnu::always_inline]] static inline NormalResult apply(const PairParams& p, const LawConstants& c,
                                                          const ContactInput& in, ContactOutput& out) {
    const Vec3& n = in.n;
    const double sqrt_rd = std::sqrt(in.r_eff * in.overlap);
    // Normal: S_n = 2 Y* sqrt(R* d), k_n = 4/3 Y* sqrt(R* d), gamma_n = -2 sqrt(5/6) beta sqrt(S_n m*).
    const double s_n = 2.0 * p.y_star * sqrt_rd;
    const double k_n = (4.0 / 3.0) * p.y_star * sqrt_rd;
    const double gamma_n = p.damp_c * std::sqrt(s_n * in.m_eff);
    const double v_n = dot(in.v_rel, n);
    double fn = k_n * in.overlap - gamma_n * v_n;
    fn = (c.limit_force & (fn < 0.0)) ? 0.0 : fn;
    out.normal_force = std::abs(fn);
    out.elastic_energy = 0.4 * k_n * in.overlap * in.overlap;  // (8/15) Y* sqrt(R*) d^(5/2)
    out.force = n * fn;
    out.torque_i = Vec3{};
    out.torque_j = Vec3{};
    return {sqrt_rd, k_n};
  }
};

// ---- tangential policies ----
struct NoTangential : NoHistory {
  static constexpr bool kOn = false;
  static constexpr ParamList0 kParams{};
  template <class S>
  static void apply(const PairParams&, const LawConstants&, const ContactInput&, const NormalResult&, double,
                    S&, ContactOutput&) {}
};

struct MindlinState {
  Vec3 spring;  // accumulated tangential displacement delta_t, m
};
struct MindlinTangential : VectorHistory<MindlinState, &MindlinState::spring> {
  static constexpr bool kOn = true;
  static constexpr std::array<double PairParams::*, 2> kParams{&PairParams::g_star, &PairParams::mu_s};
  [[gnu::always_inline]] static inline void apply(const PairParams& p, const LawConstants&,
                                                  const ContactInput& in, const NormalResult& nr, double dt,
                                                  State& state, ContactOutput& out) {
    const Vec3& n = in.n;
    // Relative velocity of the contact point, tangential part.
    const Vec3 v_c = in.v_rel - cross(in.w_i * in.arm_i + in.w_j * in.arm_j, n);
    const Vec3 v_t = v_c - n * dot(v_c, n);
    const double s_t = 8.0 * p.g_star * nr.sqrt_rd;  // k_t = S_t
    const double gamma_t = p.damp_c * std::sqrt(s_t * in.m_eff);
    Vec3& d = state.spring;
    // Keep the spring in the current tangent plane, with its length preserved (a spring along n, or none,
    // becomes zero).
    {
      const double d2 = norm2(d);
      const Vec3 dp = d - n * dot(d, n);
      const double dp2 = norm2(dp);
      const double scale = std::sqrt(d2 / std::max(dp2, kTiny));  // computed on both sides of the select
      d = dp * (dp2 > 0.0 ? scale : 0.0);
    }
    d += v_t * dt;
    // Coulomb limit on the elastic part (as LIGGGHTS' tangential history model does): when the spring
    // force exceeds mu_s |F_n| the contact slides, the spring is cut back to carry exactly the limit and
    // the force is the limit; otherwise the viscous term is added, and the sum is capped at the limit
    // without touching the spring. The spring thus only ever stores elastic energy. (Capping the sum and
    // resetting the spring to it would store the viscous part as elastic energy, which the spring gives
    // back when the contact sticks again: at mu_s ~ 1 settled packings keep popping;
    // tests/dem/test_stability.cpp, HighFrictionPackingComesToRest.)
    const double ft_max = p.mu_s * out.normal_force;
    const double fm2 = ft_max * ft_max;
    const Vec3 fe = -(d * s_t);
    const double fe2 = norm2(fe);
    const bool slide = fe2 > fm2;
    const Vec3 f_slide = fe * (ft_max / std::sqrt(std::max(fe2, kTiny)));
    Vec3 f_stick = fe - v_t * gamma_t;
    const double f2 = norm2(f_stick);
    const double cap = ft_max / std::sqrt(std::max(f2, kTiny));
    f_stick *= f2 > fm2 ? cap : 1.0;
    const Vec3 ft = select(slide, f_slide, f_stick);
    d = select(slide, -(f_slide * (1.0 / s_t)), d);
    out.force += ft;
    out.elastic_energy += 0.5 * s_t * norm2(d);  // the tangential spring's share, J
    const Vec3 cn = cross(n, ft);
    out.torque_i = -(cn * in.arm_i);
    out.torque_j = -(cn * in.arm_j);
  }
};

// ---- rolling policies ----
struct NoRolling : NoHistory {
  static constexpr bool kOn = false;
  static constexpr bool kRollingInertia = false;
  static constexpr ParamList0 kParams{};
  template <class S>
  static void apply(const PairParams&, const LawConstants&, const ContactInput&, const NormalResult&, double,
                    S&, ContactOutput&) {}
};

struct EpsdState {
  Vec3 spring_torque;  // M_k, N m
};
struct EpsdRolling : VectorHistory<EpsdState, &EpsdState::spring_torque> {
  static constexpr bool kOn = true;
  static constexpr bool kRollingInertia = true;  // reads ContactInput::inertia_r
  static constexpr std::array<double PairParams::*, 2> kParams{&PairParams::mu_r, &PairParams::eta_r};
  [[gnu::always_inline]] static inline void apply(const PairParams& p, const LawConstants& c,
                                                  const ContactInput& in, const NormalResult& nr, double dt,
                                                  State& state, ContactOutput& out) {
    const Vec3& n = in.n;
    Vec3 w_rel = in.w_i - in.w_j;
    w_rel -= n * dot(w_rel, n);  // twisting is not resisted
    const double r_r = in.r_eff;
    const double k_r = 2.25 * nr.k_n * p.mu_r * p.mu_r * r_r * r_r;
    Vec3& m_k = state.spring_torque;
    {
      const double m2 = norm2(m_k);
      const Vec3 mp = m_k - n * dot(m_k, n);
      const double mp2 = norm2(mp);
      const double scale = std::sqrt(m2 / std::max(mp2, kTiny));
      m_k = mp * (mp2 > 0.0 ? scale : 0.0);
    }
    m_k -= w_rel * (k_r * dt);
    const double m_max = p.mu_r * r_r * out.normal_force;
    const double mk2 = norm2(m_k);
    // Fully mobilised: the spring torque is cut back to the limit and the damping takes the factor f.
    const bool full = mk2 >= m_max * m_max;
    const double cut = m_max / std::sqrt(std::max(mk2, kTiny));
    m_k *= (full & (mk2 > 0.0)) ? cut : 1.0;
    const double f_full = c.rolling_f;  // loaded outside the select (a load inside it stops the vectoriser)
    const double damp_factor = full ? f_full : 1.0;
    const double e_r = 0.5 * norm2(m_k) / std::max(k_r, kTiny);
    out.elastic_energy += k_r > 0.0 ? e_r : 0.0;  // the rolling spring's share, J
    const double c_r = p.eta_r * 2.0 * std::sqrt(in.inertia_r * k_r);
    const Vec3 m = m_k - w_rel * (damp_factor * c_r);
    out.torque_i += m;
    out.torque_j -= m;
  }
};

// Constant directional torque (LIGGGHTS `rolling_friction cdt`; Ai et al. 2011 type A): a torque of
// magnitude mu_r R* k_n d against the relative angular velocity w_r = w_i - w_j, without history. k_n d is
// the elastic part of the normal force, as LIGGGHTS takes it. As in LIGGGHTS' code the direction is w_r /
// |w_r| with the twist included, and the component along n is then removed from the torque (twisting is not
// resisted); its documentation writes the rolling part of w_r in both places, which agrees unless the
// contact also twists. No torque at w_r = 0.
struct CdtRolling : NoHistory {
  static constexpr bool kOn = true;
  static constexpr bool kRollingInertia = false;
  static constexpr std::array<double PairParams::*, 1> kParams{&PairParams::mu_r};
  [[gnu::always_inline]] static inline void apply(const PairParams& p, const LawConstants&,
                                                  const ContactInput& in, const NormalResult& nr, double,
                                                  State&, ContactOutput& out) {
    const Vec3& n = in.n;
    const Vec3 w_r = in.w_i - in.w_j;
    const double w2 = norm2(w_r);
    const double m_max = p.mu_r * in.r_eff * nr.k_n * in.overlap;
    const double scale = w2 > 0.0 ? m_max / std::sqrt(std::max(w2, kTiny)) : 0.0;
    Vec3 m = w_r * scale;
    m -= n * dot(m, n);
    out.torque_i -= m;
    out.torque_j += m;
  }
};

namespace detail {
template <std::size_t... N>
constexpr auto concat_params(const std::array<double PairParams::*, N>&... lists) {
  std::array<double PairParams::*, (N + ... + 0)> out{};
  std::size_t k = 0;
  ((std::copy(lists.begin(), lists.end(), out.begin() + k), k += lists.size()), ...);
  return out;
}
}  // namespace detail

// Per-contact history of a law: empty policies take no space.
template <class Tangential, class Rolling>
struct ContactState {
  [[no_unique_address]] typename Tangential::State tan;
  [[no_unique_address]] typename Rolling::State roll;
};

template <class Tangential, class Rolling>
struct ContactLaw {
  using TangentialPolicy = Tangential;
  using RollingPolicy = Rolling;
  using State = ContactState<Tangential, Rolling>;
  static constexpr bool kTangential = Tangential::kOn;
  static constexpr bool kRolling = Rolling::kOn;
  static constexpr bool kRollingInertia = Rolling::kRollingInertia;
  static constexpr bool kHasState = !std::is_empty_v<State>;

  // The history, as the policies define it (tangential first).
  static constexpr int kStateDoubles = Tangential::kStateDoubles + Rolling::kStateDoubles;
  static void pack(const State& s, double* out) {
    Tangential::pack(s.tan, out);
    Rolling::pack(s.roll, out + Tangential::kStateDoubles);
  }
  static void unpack(const double* in, State& s) {
    Tangential::unpack(in, s.tan);
    Rolling::unpack(in + Tangential::kStateDoubles, s.roll);
  }
  static void negate(State& s) {
    Tangential::negate(s.tan);
    Rolling::negate(s.roll);
  }
  template <class Rot>
  static void rotate(State& s, const Rot& rot) {
    Tangential::rotate(s.tan, rot);
    Rolling::rotate(s.roll, rot);
  }
  // The PairParams members the law reads (what the engine's batch lanes carry).
  static constexpr auto kParams =
      detail::concat_params(HertzNormal::kParams, Tangential::kParams, Rolling::kParams);

  // Evaluate one contact with overlap > 0. `state` is the contact's history (updated in place).
  // Written without branches (every choice is a select between values computed on both sides), so that the
  // engine's batch loop over contacts vectorises; each lane gives the same result as the branching form.
  [[gnu::always_inline]] static inline void evaluate(const PairParams& p, const LawConstants& c,
                                                     const ContactInput& in, double dt, State& state,
                                                     ContactOutput& out) {
    const NormalResult nr = HertzNormal::apply(p, c, in, out);
    Tangential::apply(p, c, in, nr, dt, state.tan, out);
    Rolling::apply(p, c, in, nr, dt, state.roll, out);
  }
};

using HertzLaw = ContactLaw<NoTangential, NoRolling>;
using HertzMindlinLaw = ContactLaw<MindlinTangential, NoRolling>;
using HertzMindlinEpsdLaw = ContactLaw<MindlinTangential, EpsdRolling>;
using HertzMindlinCdtLaw = ContactLaw<MindlinTangential, CdtRolling>;

// The instantiated laws, one line each: enumerator, name (scene configs, checkpoints, --model), type. The
// enum, the names and the engine's per-law storage are all generated from this list.
#define STOCKLINE_DEM_CONTACT_LAWS(X)                             \
  X(kHertz, "hertz", HertzLaw)                                    \
  X(kHertzMindlin, "hertz_mindlin", HertzMindlinLaw)              \
  X(kHertzMindlinEpsd, "hertz_mindlin_epsd", HertzMindlinEpsdLaw) \
  X(kHertzMindlinCdt, "hertz_mindlin_cdt", HertzMindlinCdtLaw)

enum class ContactModel {
#define STOCKLINE_X(e, name, type) e,
  STOCKLINE_DEM_CONTACT_LAWS(STOCKLINE_X)
#undef STOCKLINE_X
};
inline constexpr std::size_t kContactModelCount = 0
#define STOCKLINE_X(e, name, type) +1
    STOCKLINE_DEM_CONTACT_LAWS(STOCKLINE_X)
#undef STOCKLINE_X
    ;
// The law type of a model: LawOf<ContactModel::kHertz>::type is HertzLaw.
template <ContactModel M>
struct LawOf;
#define STOCKLINE_X(e, name, law) \
  template <>                     \
  struct LawOf<ContactModel::e> { \
    using type = law;             \
  };
STOCKLINE_DEM_CONTACT_LAWS(STOCKLINE_X)
#undef STOCKLINE_X

const char* to_string(ContactModel m);
// "hertz", "hertz_mindlin", "hertz_mindlin_epsd", ...; throws core::InputError listing the supported names.
ContactModel contact_model_from_string(const std::string& name);
std::vector<std::string> contact_model_names();

}  // namespace stockline::dem
