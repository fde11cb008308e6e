#pragma once
// The config kinds stockline knows: the top-level `kind` key of a config names one, and its module's
// parser validates the rest. One line per kind in kinds.cpp.
#include <string>
#include <vector>

#include "stockline/core/config.hpp"

namespace stockline::app {

// Validate `cfg` by its `kind` with the owning module's parser; returns the kind. ConfigError on failure.
std::string validate_config(core::Config& cfg);
// The kinds this build knows.
std::vector<std::string> known_kinds();

}  // namespace stockline::app
