#pragma once
// The calibrated phi0 table: the coke-coke rolling coefficients for each natural repose angle phi0 the
// cases use, written by `stockline calibrate` on a `kind = "phi0-calibration"` config and taken by the case
// configs (`[material] contact_from = "phi0_table"`, `phi0_table_file = "PATH"`; docs/calibration.md,
// "The calibrated phi0 table"). TOML, kind = "phi0-table", written atomically:
//
//   kind = "phi0-table"
//   material = "coke"
//   heap = "funnel pour of 0.04 kg onto a 80 mm disk"
//   [[level]]
//   phi0_deg = 34.5
//   source = "calibrated"              # or "provisional" (not calibrated yet: the built-in table's values)
//   calibrated = "material.particle_particle.rolling_damping"   # the key the calibration varied
//   mu_r = 0.35                        # coke-coke rolling friction of this row
//   eta_r = 0.61                       # coke-coke rolling damping of this row
//   uncertainty = 0.2                  # of the calibrated key's value
//   status = "converged"
//   evaluations = 7
//   cpu_s = 180.0
//   contact_file = "phi0-runs/phi0-34.5-contact.toml"
//   note = ""                          # e.g. "eta_r ... out_of_reach ...; calibrated mu_r instead"
#include <filesystem>
#include <string>
#include <vector>

namespace stockline::core {

class Section;

struct Phi0Level {
  double phi0_deg = 0.0;
  std::string source = "provisional";  // "calibrated" | "provisional"
  std::string calibrated;              // key path of the calibrated coefficient ("" when provisional)
  double mu_r = 0.0, eta_r = 0.0;      // the row's coke-coke rolling friction and damping, 1
  double uncertainty = 0.0;            // of the calibrated coefficient, 1
  std::string status;
  int evaluations = 0;
  double cpu_s = 0.0;
  std::string contact_file;
  std::string note;
};

struct Phi0TableFile {
  std::string material = "coke";
  std::string heap;
  std::vector<Phi0Level> levels;  // strictly increasing phi0_deg
};

std::string to_toml(const Phi0TableFile& t);
void write_phi0_table(const std::filesystem::path& path, const Phi0TableFile& t);
// Strict reader (ConfigError naming file, line and key); `text` receives the file's text.
Phi0TableFile read_phi0_table(const std::filesystem::path& path, std::string* text = nullptr);
// From the root of a loaded file whose `kind` has been read (check-config).
Phi0TableFile parse_phi0_table(Section& root);

}  // namespace stockline::core
