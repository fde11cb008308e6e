#include "stockline/dem/scenes/sweep.hpp"

#include <set>

#include "stockline/dem/scenes/charging.hpp"
#include "stockline/dem/scenes/repose.hpp"
#include "stockline/dem/scenes/trajectory.hpp"

namespace stockline::dem::scenes {

SweepConfig parse_sweep_config(core::Section& root) {
  SweepConfig s;
  s.name = root.string_or("name", "sweep", "name of the sweep");
  const auto cases = root.strings_or("cases", {}, "case config files (relative to this file)");
  if (cases.empty()) root.fail("cases", "needs at least one case config file");
  s.sets = root.strings_or("set", {}, "overrides applied to every case, key.path=value (like --set)");
  const std::filesystem::path self = root.source_name();
  const std::filesystem::path base = self.parent_path();
  std::set<std::string> stems;
  for (const auto& c : cases) {
    std::filesystem::path p = std::filesystem::path(c).is_absolute() ? std::filesystem::path(c) : base / c;
    std::error_code ec;
    if (!std::filesystem::exists(p, ec))
      root.fail("cases", "case file '" + c + "' not found (looked at " + p.string() + ")");
    if (std::filesystem::equivalent(p, self, ec))
      root.fail("cases", "case '" + c + "' is this sweep itself; a case must be a scene config");
    if (!stems.insert(p.stem().string()).second)
      root.fail("cases",
                "two cases share the file name '" + p.stem().string() + "'; their outputs would collide");
    s.cases.push_back(p.lexically_normal());
  }
  root.finish();
  // Every case is read with the sweep's overrides now, so a bad case or a misspelt `set` key is reported
  // before the first case runs.
  for (const auto& p : s.cases) validate_sweep_case(p, s.sets);
  return s;
}

void validate_sweep_case(const std::filesystem::path& file, const std::vector<std::string>& sets) {
  try {
    core::Config cfg = core::Config::load_file(file);
    for (const auto& set : sets) cfg.set(set);
    core::Section r = cfg.root();
    const std::string kind =
        r.choice("kind", {"repose", "trajectory", "charging"}, "scene kind of a sweep case");
    if (kind == "repose")
      parse_repose_config(r);
    else if (kind == "trajectory")
      parse_trajectory_config(r);
    else
      parse_charging_config(r);
  } catch (const core::InputError& e) {
    throw core::InputError("sweep case " + file.string() + ": " + e.what());
  }
}

std::filesystem::path sweep_output(const SweepConfig& s, std::size_t i,
                                   const std::filesystem::path& out_dir) {
  return out_dir / (s.cases.at(i).stem().string() + ".h5");
}

}  // namespace stockline::dem::scenes
