#include "kinds.hpp"

#include <algorithm>
#include <functional>
#include <map>

#if STOCKLINE_HAVE_GROWTH
#include "stockline/growth/angle_laws.hpp"
#include "stockline/growth/growth_config.hpp"
#elif STOCKLINE_HAVE_FIT
#include "stockline/fit/angle_law.hpp"
#endif
#if STOCKLINE_HAVE_CALIBRATE
#include "stockline/calibrate/config.hpp"
#endif
#if STOCKLINE_HAVE_DESIGN
#include "stockline/design/config.hpp"
#endif

#if STOCKLINE_HAVE_DEM
#include "stockline/dem/scenes/registry.hpp"
#include "stockline/dem/scenes/sweep.hpp"
#endif

#include "stockline/core/contact_file.hpp"
#include "stockline/core/phi0_table_file.hpp"
#include "study_accuracy.hpp"

namespace stockline::app {

namespace {
using Parser = std::function<void(core::Section&)>;
// Each module adds its kinds here: the parser reads (and thereby validates) the whole config.
const std::map<std::string, Parser>& parsers() {
  static const std::map<std::string, Parser> p = {
#if STOCKLINE_HAVE_DEM
    {"sweep", [](core::Section& r) { dem::scenes::parse_sweep_config(r); }},
#endif
#if STOCKLINE_HAVE_CALIBRATE
    {"calibration", [](core::Section& r) { calibrate::parse_calibration(r); }},
    {"phi0-calibration", [](core::Section& r) { calibrate::parse_phi0_calibration(r); }},
#endif
#if STOCKLINE_HAVE_GROWTH
    {"angle-law", [](core::Section& r) { growth::parse_angle_law(r); }},
    {"growth", [](core::Section& r) { growth::parse_growth_config(r); }},
#elif STOCKLINE_HAVE_FIT
    {"angle-law", [](core::Section& r) { fit::read_angle_law(r); }},  // fit's reader when growth/ is off
#endif
#if STOCKLINE_HAVE_DESIGN
    {"design", [](core::Section& r) { design::parse_design_config(r); }},
#endif
    {"accuracy-study", [](core::Section& r) { parse_accuracy_study(r, r.source_name()); }},
    {"contact-parameters", [](core::Section& r) { core::parse_contact_file(r); }},
    {"phi0-table", [](core::Section& r) { core::parse_phi0_table(r); }},
  };
  return p;
}

// The parser of a kind: a DEM scene from the scene registry, else one of the list above.
Parser parser_of(const std::string& kind) {
#if STOCKLINE_HAVE_DEM
  if (const auto* scene = dem::scenes::find_scene(kind)) return scene->validate;
#endif
  return parsers().at(kind);
}
}  // namespace

std::vector<std::string> known_kinds() {
  std::vector<std::string> out;
  for (const auto& [k, v] : parsers()) out.push_back(k);
#if STOCKLINE_HAVE_DEM
  for (const auto& name : dem::scenes::scene_names()) out.push_back(name);
  std::sort(out.begin(), out.end());
#endif
  return out;
}

std::string validate_config(core::Config& cfg) {
  core::Section root = cfg.root();
  std::vector<std::string> kinds = known_kinds();
  if (kinds.empty()) kinds.push_back("(none built yet)");
  const std::string kind = root.choice("kind", kinds, "what this config describes");
  parser_of(kind)(root);
  return kind;
}

}  // namespace stockline::app
