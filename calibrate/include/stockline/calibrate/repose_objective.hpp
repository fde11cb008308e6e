#pragma once
// The repose-test objective: one replicate = one run of the DEM natural repose test
// (dem::scenes::run_repose_test, the seed's natural stacking experiment, Fig. 4) at a parameter vector
// and an insertion seed; the measured angle is the mean of the sectors' flank-fit angles.
//
// A parameter is a numeric key of the scene table, named by its TOML key path (the path it has in a
// `kind = "repose"` config, e.g. "material.particle_particle.rolling_damping"). A replicate applies its
// values with the config's own setter (core::Config::set on a clone of the calibration config) and parses
// the scene again, so every value goes through the scene's parser and its range checks. Known keys, with
// short aliases and default bounds (nominal values: the scene's [material], by default the seed's coke,
// Table 4; physics.md "Rolling resistance"):
//   material.particle_particle.rolling_damping  eta_r       coke-coke rolling viscous damping (Eq. 8) [0.05,
//   1] material.particle_wall.rolling_damping      eta_r_wall  coke-wall rolling viscous damping [0.05, 1]
//   material.particle_particle.rolling_friction mu_r        coke-coke rolling friction (Eq. 5-7)      [0.05,
//   0.8] material.particle_particle.sliding_friction mu_s        coke-coke sliding friction [0.2, 1]
//   material.particle_wall.rolling_friction     mu_r_wall   coke-wall rolling friction                [0.05,
//   0.8] material.particle_wall.sliding_friction     mu_s_wall   coke-wall sliding friction [0.2, 1]
// Any other numeric key of the scene may be calibrated too; it has no default bounds.
//
// The history signature is the scene's resolved config (core::Config::resolved(): every key the scene
// parser read, defaults included), so a history is resumed only for the same scene.
#include <string>
#include <utility>
#include <vector>

#include "stockline/calibrate/objective.hpp"
#include "stockline/core/config.hpp"
#include "stockline/dem/scenes/repose.hpp"

namespace stockline::calibrate {

class ReposeObjective final : public Objective {
 public:
  // Reads the `[scene]` table (the content of a `kind = "repose"` config) with the scene's parser.
  // `requested`: the names the calibration asks for; a key path that is not one of the known
  // parameters becomes an extra parameter when the scene has a numeric value under it.
  static ReposeObjective parse(core::Section& scene, const std::vector<std::string>& requested = {});

  std::string name() const override { return "repose"; }
  const std::vector<ParameterSpec>& parameters() const override { return specs_; }
  ReplicateResult run(std::span<const double> values, std::uint64_t seed) const override;
  std::vector<std::pair<std::string, std::string>> signature() const override { return signature_; }
  std::vector<std::string> signature_defaults() const override { return defaults_; }
  void check(std::span<const double> values) const override;
  const dem::scenes::ReposeConfig& scene() const { return scene_; }
  // The scene as it runs at `values` (one per parameters() entry): the config with every parameter set.
  dem::scenes::ReposeConfig scene_at(std::span<const double> values) const;
  // The scene table's resolved entries (paths relative to the scene table), for the signature and for
  // the contact-parameter file's record of the fidelity.
  const std::vector<core::ResolvedEntry>& resolved() const { return resolved_; }

 private:
  ReposeObjective(core::Config base, std::string prefix, dem::scenes::ReposeConfig scene);

  core::Config base_;   // the calibration config as read (clone() per replicate)
  std::string prefix_;  // the scene table's path in it, e.g. "scene"
  dem::scenes::ReposeConfig scene_;
  std::vector<ParameterSpec> specs_;
  std::vector<core::ResolvedEntry> resolved_;
  std::vector<std::pair<std::string, std::string>> signature_;
  std::vector<std::string> defaults_;
};

}  // namespace stockline::calibrate
