#include "stockline/fit/terms.hpp"

#include <stdexcept>

namespace stockline::fit {

std::vector<std::string> default_terms(const std::string& surface) {
  if (surface == "a_in" || surface == "b_in") return {"phi0^2", "phi0", "theta_ch", "1"};
  if (surface == "a_out" || surface == "b_out") return {"phi0^2", "phi0", "1"};
  throw std::invalid_argument("unknown surface '" + surface + "' (a_in, b_in, a_out, b_out)");
}

}  // namespace stockline::fit
