#include "kinds.hpp"

#include <functional>
#include <map>

#if STOCKLINE_HAVE_GROWTH
#include "stockline/growth/angle_laws.hpp"
#endif
#if STOCKLINE_HAVE_CALIBRATE
#include "stockline/calibrate/config.hpp"
#endif

#include "study_accuracy.hpp"

namespace stockline::app {

namespace {
using Parser = std::function<void(core::Section&)>;
// Each module adds its kinds here: the parser reads (and thereby validates) the whole config.
const std::map<std::string, Parser>& parsers() {
  static const std::map<std::string, Parser> p = {
#if STOCKLINE_HAVE_CALIBRATE
      {"calibration", [](core::Section& r) { calibrate::parse_calibration(r); }},
#endif
#if STOCKLINE_HAVE_GROWTH
      {"angle-law", [](core::Section& r) { growth::parse_angle_law(r); }},
#endif
      {"accuracy-study", [](core::Section& r) { parse_accuracy_study(r, r.source_name()); }},
  };
  return p;
}
}  // namespace

std::vector<std::string> known_kinds() {
  std::vector<std::string> out;
  for (const auto& [k, v] : parsers()) out.push_back(k);
  return out;
}

std::string validate_config(core::Config& cfg) {
  core::Section root = cfg.root();
  std::vector<std::string> kinds = known_kinds();
  if (kinds.empty()) kinds.push_back("(none built yet)");
  const std::string kind = root.choice("kind", kinds, "what this config describes");
  parsers().at(kind)(root);
  return kind;
}

}  // namespace stockline::app
