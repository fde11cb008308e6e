#include "kinds.hpp"

#include <algorithm>
#include <functional>
#include <map>

#include "stockline/core/angle_law_file.hpp"
#include "stockline/core/contact_file.hpp"
#include "stockline/core/phi0_table_file.hpp"
#include "study_accuracy.hpp"

namespace stockline::app {

namespace {
std::map<std::string, KindParser>& parsers() {
  static std::map<std::string, KindParser> p = {
      {"angle-law", [](core::Section& r) { core::parse_angle_law_file(r); }},
      {"accuracy-study", [](core::Section& r) { parse_accuracy_study(r, r.source_name()); }},
      {"contact-parameters", [](core::Section& r) { core::parse_contact_file(r); }},
      {"phi0-table", [](core::Section& r) { core::parse_phi0_table(r); }},
  };
  return p;
}
}  // namespace

bool register_kinds(std::vector<std::pair<std::string, KindParser>> kinds) {
  for (auto& [name, parser] : kinds) parsers()[name] = std::move(parser);
  return true;
}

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
