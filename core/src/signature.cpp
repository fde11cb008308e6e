#include "stockline/core/signature.hpp"

#include <algorithm>

namespace stockline::core {

std::string signature_difference(const Signature& stored, const Signature& current,
                                 const std::vector<std::string>& current_defaults) {
  for (const auto& [k, v] : stored) {
    bool found = false;
    for (const auto& [k2, v2] : current) {
      if (k2 != k) continue;
      found = true;
      if (v2 != v) return k + " = " + v + " in the history, " + v2 + " now";
    }
    if (!found) return k + " = " + v + " in the history, absent now";
  }
  for (const auto& [k2, v2] : current) {
    bool found = false;
    for (const auto& [k, v] : stored) found = found || k == k2;
    const bool defaulted =
        std::find(current_defaults.begin(), current_defaults.end(), k2) != current_defaults.end();
    if (!found && !defaulted) return k2 + " = " + v2 + " now, absent in the history";
  }
  return "";
}

}  // namespace stockline::core
