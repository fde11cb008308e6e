#pragma once
// The config kinds stockline knows: the top-level `kind` key of a config names one, and its module's
// parser validates the rest. The kinds of core and apps are listed in kinds.cpp; a module's kinds are
// registered by the subcommand file that runs them (register_kinds at static initialisation), which is
// compiled only when the module is built.
#include <functional>
#include <string>
#include <utility>
#include <vector>

#include "stockline/core/config.hpp"

namespace stockline::app {

// Reads (and thereby validates) the whole config after `kind`.
using KindParser = std::function<void(core::Section&)>;
// Adds kinds; returns true so that a namespace-scope constant can hold the call.
bool register_kinds(std::vector<std::pair<std::string, KindParser>> kinds);

// Validate `cfg` by its `kind` with the owning module's parser; returns the kind. ConfigError on failure.
std::string validate_config(core::Config& cfg);
// The kinds this build knows.
std::vector<std::string> known_kinds();

}  // namespace stockline::app
