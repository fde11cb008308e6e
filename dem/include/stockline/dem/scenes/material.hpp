#pragma once
// The granular material of a DEM scene: size distribution, elastic properties and contact coefficients,
// read from the `[material]` table of a scene config (docs/scenes.md, "Material").
//
// Defaults are the seed's coke (Wu et al. 2024, Tables 2-4; physics.md "Seed parameter set"):
//   radii 0.6, 1.125, 1.7, 2.325, 2.65 mm at 4, 21, 46, 24, 5 wt%; G = 5 MPa, nu = 0.22, rho = 1000 kg/m3;
//   coke-coke e 0.18, mu_s 0.57, mu_r 0.35, eta_r 0.32; coke-wall e 0.17, mu_s 0.50, mu_r 0.30, eta_r 0.64.
// The seed's Table 4 calls mu_r the "rolling stiffness coefficient"; we treat it as the EPSD rolling friction
// coefficient mu_r (physics.md).
//
// The natural repose angle phi0 is a material property in the seed (Tables 7-8 vary it from 28.5 to 37.5
// deg). A DEM case needs contact parameters instead: `contact_from = "phi0_table"` maps phi0 to the coke-coke
// rolling friction mu_r by linear interpolation in a table (Phi0Table). The built-in table is provisional
// (see docs/scenes.md, "phi0 -> contact parameters"); a calibration run replaces it by giving the table
// in the config (`phi0_table_deg`, `phi0_table_mu_r`, `phi0_table_eta_r`). phi0 is always recorded in the
// output.
#include <cstdint>
#include <string>
#include <vector>

#include "stockline/core/config.hpp"
#include "stockline/core/contact_file.hpp"
#include "stockline/core/store.hpp"

namespace stockline::dem::scenes {

// Contact coefficients of one material pair (physics.md).
struct ContactPair {
  double restitution = 0.18;  // e, 1
  double mu_s = 0.57;         // sliding friction, 1
  double mu_r = 0.35;         // EPSD rolling friction mu_r, 1 (seed Eq. 5-7, k_r = 2.25 k_n mu_r^2 R*^2)
  double eta_r = 0.32;        // EPSD rolling viscous damping ratio, 1 (seed Eq. 6-7)
};

// phi0 -> (coke-coke mu_r, eta_r), linear in phi0 between rows; outside the table: refused.
struct Phi0Table {
  std::vector<double> phi0_deg;
  std::vector<double> mu_r;
  std::vector<double> eta_r;
  // The provisional built-in table (docs/scenes.md). Contains the seed's coke point (34 deg: 0.35, 0.32).
  static Phi0Table provisional();
  // Interpolated pair for phi0; throws core::InputError outside [front, back].
  std::pair<double, double> lookup(double phi0) const;
};

struct MaterialConfig {
  std::string name = "coke";
  std::vector<double> radii_m;            // size classes, m (seed Table 2)
  std::vector<double> mass_fractions;     // mass fraction of each class, 1, sums to 1 (normalised on read)
  double radius_scale = 1.0;              // coarse graining: every radius multiplied by this factor, 1
  double shear_modulus_pa = 5e6;          // G, Pa
  double poisson = 0.22;                  // nu, 1
  double density_kg_per_m3 = 1000.0;      // particle density, kg/m3
  double phi0_deg = 34.0;                 // natural repose angle (recorded; drives the table lookup), deg
  std::string contact_from = "explicit";  // "explicit" | "phi0_table" | "calibration"
  ContactPair particle_particle;          // coke-coke
  ContactPair particle_wall{0.17, 0.50, 0.30, 0.64};  // coke-wall
  double rolling_f = 0.0;                             // EPSD factor f of Eq. 6 (seed: 0), 1
  std::string contact_model = "hertz_mindlin_epsd";   // the engine's contact law (contact_model_names())
  double bulk_density_kg_per_m3 =
      600.0;  // bulk density used to convert mass to volume in the growth law, kg/m3
  // contact_from = "calibration": the contact-parameter file (core/contact_file.hpp) as given in the
  // config, the path it was read from, its text (recorded in the result) and its content.
  // contact_from = "phi0_table" with phi0_table_file: the table file as given, as read, and its text.
  std::string phi0_table_file;
  std::string phi0_table_path;
  std::string phi0_table_text;
  std::string calibration_file;
  std::string calibration_path;
  std::string calibration_text;
  core::ContactFile calibration;
  // What the reader noticed but did not refuse (another fidelity than the calibration's, ...); printed by
  // `stockline simulate` and recorded in the result.
  std::vector<std::string> warnings;

  double min_radius() const;
  double max_radius() const;
  // Mean particle mass by number for the distribution, kg.
  double mean_particle_mass() const;
};

// Read `[material]` (all keys optional; defaults above). Calls finish() on the table.
// contact_from = "calibration" takes the coefficients named in `calibration_file` (a contact-parameter
// file of `stockline calibrate`); a file of another material, a key it lacks (`calibration_parameters`)
// or a key of the file that is not a contact coefficient here is refused, naming file and key.
MaterialConfig parse_material(core::Section& material);

// After the scene's [run] is read: a warning in `m.warnings` for each way the run's fidelity (size
// classes, coarse graining, time step) differs from the calibration's (contact_from = "calibration").
void note_calibration_fidelity(MaterialConfig& m, double dt_fraction, double dt_s);

// Record where the contact coefficients came from in a result: root attribute contact_from and, with a
// calibration file, /contact/calibration_file (path), /contact/calibration_text (the file's text) and the
// warnings (/contact/warnings). Writes nothing else for explicit coefficients without warnings.
void write_contact_source(core::H5Writer& w, const MaterialConfig& m);

}  // namespace stockline::dem::scenes
