#pragma once
// Output of a design: the `design` HDF5 file (history, result, candidates, identifiability, target and
// predicted stock lines; layout in docs/hdf5-layout.md and docs/design.md), the program as a
// `[[charging.rings]]` list, and a complete growth config that charges it.
#include <string>

#include "stockline/core/config.hpp"
#include "stockline/core/store.hpp"
#include "stockline/design/designer.hpp"

namespace stockline::design {

// The program as a TOML `[charging]` table with one `[[charging.rings]]` per ring (angles with 10 significant
// digits, so that `stockline growth` reproduces the design's prediction).
std::string program_toml(const Program& p);

// A `kind = "growth"` config: the design config's growth sections as resolved (defaults filled in, file paths
// made absolute), the design's model, and the program.
std::string growth_config_text(const core::Config& design_config, const DesignConfig& cfg, const Program& p);

// Everything but the history (save_history writes that) and the provenance.
void write_design(core::H5Writer& w, const DesignConfig& cfg, const DesignResult& r,
                  const std::string& program, const std::string& growth_config);

}  // namespace stockline::design
