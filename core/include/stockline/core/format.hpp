#pragma once
// Numbers as text: the one set of formatters for messages, reports and written files, so that a number is
// spelt the same way wherever it appears. All use the C locale.
#include <string>

namespace stockline::core {

// printf "%.*g": `significant` significant digits, trailing zeros dropped (what an ostream with
// precision(significant) writes; the default 6 is what `os << v` writes).
std::string format_g(double v, int significant = 6);
// printf "%.*f": `decimals` digits after the point.
std::string format_fixed(double v, int decimals);
// The shortest text that reads back as the same double (std::to_chars).
std::string format_shortest(double v);
// A TOML float: format_shortest (significant = 0) or format_g(v, significant), with ".0" appended when the
// text would otherwise read as an integer ("15" -> "15.0"; "1e-05", "nan" and "inf" stay as they are).
std::string format_toml_float(double v, int significant = 0);

}  // namespace stockline::core
