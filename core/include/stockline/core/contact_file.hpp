#pragma once
// The contact-parameter file: the result of `stockline calibrate`, taken by reference by the scene configs
// (`[material] contact_from = "calibration"`, `calibration_file = "PATH"`; docs/calibration.md, "The
// contact-parameter file"). TOML, written atomically (temporary name, rename):
//
//   kind = "contact-parameters"
//   material = "coke"                  # [material] name of the calibrated scene
//   status = "converged"               # the calibration's status (converged, not_reached)
//   target_angle_deg = 34.5            # the angle of repose it was calibrated against
//   angle_deg = 34.1                   # measured at the calibrated point (fresh seeds when re-checked)
//   angle_stderr_deg = 0.4
//   evaluations = 7                    # DEM evaluations in the history
//   replicate_runs = 28
//   cpu_s = 190.0                      # CPU time of all evaluations
//   calibration_config = "calibration.toml"   # relative to this file's folder
//   history = "calibration.h5"                # relative to this file's folder
//   note = ""                          # e.g. why a fallback parameter was calibrated instead
//   stockline_version = "..."   git_revision = "..."   created_utc = "..."
//
//   [[parameter]]                      # one per calibrated parameter
//   key = "material.particle_particle.rolling_damping"   # its key path in a scene config
//   alias = "eta_r"
//   value = 0.41
//   uncertainty = 0.12
//   unit = "1"
//
//   [fidelity]                         # what the calibration ran at
//   radii_mm = [1.7, 2.325, 2.65]      # size classes used (after min_radius_mm), and their mass shares
//   mass_percent = [61.3, 32.0, 6.7]
//   radius_scale = 1.0
//   dt_fraction = 0.3                  # time step: fraction of the stable bound (or dt_s when set)
//   dt_s = 0.0
//   heap = "funnel onto a 80 mm disk, 0.04 kg"
//   base_diameter_mm = 80.0
//   mass_kg = 0.04
#include <filesystem>
#include <string>
#include <vector>

namespace stockline::core {

struct ContactParameter {
  std::string key;    // key path in a scene config, e.g. "material.particle_particle.rolling_damping"
  std::string alias;  // short name ("eta_r"), may be empty
  double value = 0.0;
  double uncertainty = 0.0;  // one standard uncertainty, same unit
  std::string unit = "1";
};

// The fidelity a calibration ran at: the parts of a scene that change the angle a parameter set gives.
struct ContactFidelity {
  std::vector<double> radii_mm;      // size classes (after truncation), mm
  std::vector<double> mass_percent;  // their mass shares, wt%
  double radius_scale = 1.0;         // coarse-graining factor, 1
  double dt_fraction = 0.0;          // time step as a fraction of the stable bound, 1
  double dt_s = 0.0;                 // explicit time step (0: by fraction), s
  std::string heap;                  // the repose heap, in words
  double base_diameter_mm = 0.0;     // the heap's base disk, mm
  double mass_kg = 0.0;              // mass poured, kg
};

struct ContactFile {
  std::string material = "coke";
  std::string status;
  double target_angle_deg = 0.0;
  double angle_deg = 0.0;
  double angle_stderr_deg = 0.0;
  int evaluations = 0;
  int replicate_runs = 0;
  double cpu_s = 0.0;
  std::string calibration_config;
  std::string history;
  std::string note;  // what the calibration said about the parameter choice (a fallback, ...), or ""
  std::string stockline_version, git_revision, created_utc;
  std::vector<ContactParameter> parameters;
  ContactFidelity fidelity;

  // The parameter with this key path (or alias), or nullptr.
  const ContactParameter* find(const std::string& key) const;
};

// TOML text of the file (round trip: read_contact_file(write) gives the same values, bit for bit).
std::string to_toml(const ContactFile& f);
// Write atomically (temporary file beside the target, then rename). InputError when it cannot be written.
void write_contact_file(const std::filesystem::path& path, const ContactFile& f);
// Read and validate (strict: unknown keys, a wrong kind, a missing value are ConfigError naming file,
// line and key). `text` (optional) receives the file's text, for provenance.
ContactFile read_contact_file(const std::filesystem::path& path, std::string* text = nullptr);
class Section;
// The same from the root of a loaded file whose `kind` has been read (for check-config).
ContactFile parse_contact_file(Section& root);

// How a run's fidelity differs from the calibration's, one plain sentence per difference naming both
// ("size classes 0.6, 1.125, ... mm here, 1.7, 2.325, 2.65 mm in the calibration"); empty when the same.
std::vector<std::string> fidelity_differences(const ContactFidelity& calibration, const ContactFidelity& run);

}  // namespace stockline::core
