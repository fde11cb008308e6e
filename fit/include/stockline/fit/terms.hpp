#pragma once
// Terms of the coefficient surfaces (Eq. 10-13 of Wu et al. 2024) under fit/'s names: the grammar is core's
// (stockline/core/angle_law_file.hpp), shared with the angle-law reader, so that every file refit writes
// can be read by `stockline growth`. The set of terms of a surface is data (a CLI option or the angle-law
// file), so a stock-line-depth term needs no code change.
#include <string>
#include <vector>

#include "stockline/core/angle_law_file.hpp"

namespace stockline::fit {

using CaseParams = core::LawCaseParams;
using Term = core::LawTerm;
using core::angle_law_terms;
using core::kSurfaceNames;
using core::parse_terms;
using core::term_texts;
using core::term_variables;

// The paper's term sets: Eq. 10-11 (inner: phi0^2, phi0, theta_ch, 1) and Eq. 12-13 (outer: phi0^2, phi0, 1).
std::vector<std::string> default_terms(const std::string& surface);

}  // namespace stockline::fit
