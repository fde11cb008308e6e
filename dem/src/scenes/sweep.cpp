#include "stockline/dem/scenes/sweep.hpp"

#include <set>

namespace stockline::dem::scenes {

SweepConfig parse_sweep_config(core::Section& root) {
  SweepConfig s;
  s.name = root.string_or("name", "sweep", "name of the sweep");
  const auto cases = root.strings_or("cases", {}, "case config files (relative to this file)");
  if (cases.empty()) root.fail("cases", "needs at least one case config file");
  const std::filesystem::path base = std::filesystem::path(root.source_name()).parent_path();
  std::set<std::string> stems;
  for (const auto& c : cases) {
    std::filesystem::path p = std::filesystem::path(c).is_absolute() ? std::filesystem::path(c) : base / c;
    if (!std::filesystem::exists(p))
      root.fail("cases", "case file '" + c + "' not found (looked at " + p.string() + ")");
    if (!stems.insert(p.stem().string()).second)
      root.fail("cases",
                "two cases share the file name '" + p.stem().string() + "'; their outputs would collide");
    s.cases.push_back(p.lexically_normal());
  }
  s.sets = root.strings_or("set", {}, "overrides applied to every case, key.path=value (like --set)");
  root.finish();
  return s;
}

std::filesystem::path sweep_output(const SweepConfig& s, std::size_t i,
                                   const std::filesystem::path& out_dir) {
  return out_dir / (s.cases.at(i).stem().string() + ".h5");
}

}  // namespace stockline::dem::scenes
