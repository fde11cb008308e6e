#pragma once
// Angle-law files (`kind = "angle-law"`, docs/angle-law-format.md) under fit/'s names: the file, its reader
// and its writer are core's (stockline/core/angle_law_file.hpp); refit fills an AngleLaw and writes it.
#include "stockline/core/angle_law_file.hpp"

namespace stockline::fit {

using LawCase = core::AngleLawCase;
using LawSurface = core::AngleLawSurface;
using AngleLaw = core::AngleLawFile;

// Read everything after `kind` from the root table (core::parse_angle_law_file).
inline AngleLaw read_angle_law(core::Section& root) { return core::parse_angle_law_file(root); }
// Load a file, check kind == "angle-law", read it (core::load_angle_law_file).
inline AngleLaw load_angle_law(const std::filesystem::path& file) { return core::load_angle_law_file(file); }
using core::angle_law_toml;

}  // namespace stockline::fit
