#include "stockline/core/format.hpp"

#include <charconv>
#include <cstdio>

namespace stockline::core {

std::string format_g(double v, int significant) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*g", significant, v);
  return buf;
}

std::string format_fixed(double v, int decimals) {
  char buf[512];  // 1e308 with its digits before the point fits
  std::snprintf(buf, sizeof buf, "%.*f", decimals, v);
  return buf;
}

std::string format_shortest(double v) {
  char buf[64];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);
  return std::string(buf, r.ptr);
}

std::string format_toml_float(double v, int significant) {
  std::string s = significant > 0 ? format_g(v, significant) : format_shortest(v);
  if (s.find_first_of(".eni") == std::string::npos) s += ".0";
  return s;
}

}  // namespace stockline::core
