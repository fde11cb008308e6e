#pragma once
// Materials and the per-material-pair parameter table (physics.md, "Effective properties").
// Walls carry a material too: wall-particle contacts use the same table with R* = r_i and m* = m_i.
#include <cstdint>
#include <string>
#include <vector>

namespace stockline::dem {

using MaterialId = std::uint16_t;

// Elastic properties of one material.
struct Material {
  std::string name = "coke";
  double shear_modulus_pa = 5e6;      // G, Pa (seed Table 3: coke 5 MPa)
  double poisson = 0.22;              // nu, 1
  double density_kg_per_m3 = 1000.0;  // rho, kg/m3 (walls: unused)
  double youngs_modulus() const { return 2.0 * shear_modulus_pa * (1.0 + poisson); }  // Y = 2G(1+nu)
};

// Contact coefficients of one material pair (physics.md; seed Table 4).
struct Interaction {
  double restitution = 0.18;  // e, 1 (0 < e <= 1)
  double mu_s = 0.57;         // sliding (Coulomb) friction, 1
  double mu_r = 0.35;   // EPSD rolling friction coefficient, 1 (seed Table 4 "rolling stiffness coefficient")
  double eta_r = 0.32;  // EPSD rolling viscous damping ratio, 1
};

// How the normal damping coefficient follows from the restitution e (docs/physics.md, "Damping"):
//  - kExactRestitution (default): the coefficient c in gamma_n = c sqrt(S_n m*) is solved (once per pair)
//  from
//    the dimensionless damped-Hertz impact so that a binary collision rebounds with exactly e. For this
//    damping form e depends on c only (not on stiffness, mass, radius or speed), so one solve per pair
//    suffices.
//  - kFormula: c = -2 sqrt(5/6) beta, beta = ln e / sqrt(ln^2 e + pi^2), the EDEM / LIGGGHTS expression
//    (physics.md). With the no-attraction clamp it rebounds faster than e (e = 0.5 gives 0.55).
enum class DampingMode { kExactRestitution, kFormula };

// Restitution of a binary Hertz impact with damping coefficient c (gamma_n = c sqrt(S_n m*)), from the
// dimensionless equation x'' = -x^1.5 - c sqrt(3/2) x^0.25 x', x(0) = 0, x'(0) = 1.
double realised_restitution(double damp_c, bool limit_force);
// The coefficient c that rebounds with restitution e (bisection on realised_restitution).
double damping_for_restitution(double e, bool limit_force);

// What the force loop reads for one pair, precomputed once when the simulation is initialised.
struct PairParams {
  double y_star = 0.0;  // 1/Y* = (1-nu_i^2)/Y_i + (1-nu_j^2)/Y_j, Pa
  double g_star = 0.0;  // 1/G* = (2-nu_i)/G_i + (2-nu_j)/G_j, Pa
  double beta = 0.0;    // ln(e)/sqrt(ln(e)^2 + pi^2) (<= 0), 1
  double damp_c = 0.0;  // c >= 0 with gamma = c sqrt(S m*) (DampingMode), 1
  double mu_s = 0.0;
  double mu_r = 0.0;
  double eta_r = 0.0;
  double restitution = 1.0;
};

// Symmetric table of PairParams over n materials (row-major n x n).
class PairTable {
 public:
  PairTable() = default;
  // `interactions` is n x n row-major and must be symmetric; throws core::InputError otherwise.
  PairTable(const std::vector<Material>& materials, const std::vector<Interaction>& interactions,
            DampingMode mode = DampingMode::kExactRestitution, bool limit_force = true);
  const PairParams& operator()(MaterialId a, MaterialId b) const { return table_[a * n_ + b]; }
  std::size_t size() const { return n_; }
  static PairParams combine(const Material& a, const Material& b, const Interaction& ab,
                            DampingMode mode = DampingMode::kExactRestitution, bool limit_force = true);

 private:
  std::size_t n_ = 0;
  std::vector<PairParams> table_;
};

}  // namespace stockline::dem
