#include "engine.hpp"
#include "stockline/core/errors.hpp"
#include "stockline/core/store.hpp"

namespace stockline::dem {
void Simulation::write_checkpoint(const std::filesystem::path&) const { throw core::InputError("checkpoint: not yet"); }
void Simulation::read_checkpoint(const std::filesystem::path&) { throw core::InputError("checkpoint: not yet"); }
}  // namespace stockline::dem
