#pragma once
// The repose-test objective: one replicate = one run of the DEM natural repose test
// (dem::scenes::run_repose_test, the seed's natural stacking experiment, Fig. 4) at a parameter vector
// and an insertion seed; the measured angle is the mean of the sectors' flank-fit angles.
//
// Parameters (config names; nominal values are the scene's [material] values, by default the seed's coke,
// Table 4; physics.md "Rolling resistance"):
//   eta_r       coke-coke rolling viscous damping ratio (Eq. 8)   default bounds [0.05, 1.0]
//   eta_r_wall  coke-wall rolling viscous damping ratio           default bounds [0.05, 1.0]
//   mu_r        coke-coke rolling friction coefficient (Eq. 5-7)  default bounds [0.05, 0.8]
//   mu_s        coke-coke sliding friction coefficient            default bounds [0.2, 1.0]
//   mu_r_wall   coke-wall rolling friction coefficient            default bounds [0.05, 0.8]
//   mu_s_wall   coke-wall sliding friction coefficient            default bounds [0.2, 1.0]
#include "stockline/calibrate/objective.hpp"
#include "stockline/core/config.hpp"
#include "stockline/dem/scenes/repose.hpp"

namespace stockline::calibrate {

class ReposeObjective final : public Objective {
 public:
  explicit ReposeObjective(dem::scenes::ReposeConfig scene,
                           std::vector<std::pair<std::string, std::string>> signature);
  // Reads the embedded `[scene]` table (the content of a `kind = "repose"` config) with the scene's parser.
  static ReposeObjective parse(core::Section& scene);

  std::string name() const override { return "repose"; }
  const std::vector<ParameterSpec>& parameters() const override { return specs_; }
  ReplicateResult run(std::span<const double> values, std::uint64_t seed) const override;
  std::vector<std::pair<std::string, std::string>> signature() const override { return signature_; }
  const dem::scenes::ReposeConfig& scene() const { return scene_; }

 private:
  dem::scenes::ReposeConfig scene_;
  std::vector<ParameterSpec> specs_;
  std::vector<std::pair<std::string, std::string>> signature_;
};

}  // namespace stockline::calibrate
