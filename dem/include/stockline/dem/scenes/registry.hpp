#pragma once
// The DEM scenes by name (`kind` of a scene config): what `stockline simulate` runs and `check-config`
// validates. Adding a scene: its config, run and result writer (dem/src/scenes/NAME.cpp and its header),
// one entry in dem/src/scenes/registry.cpp, and its section in docs/scenes.md (docs/extending.md).
#include <cstdint>
#include <filesystem>
#include <functional>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "stockline/core/config.hpp"
#include "stockline/core/store.hpp"
#include "stockline/dem/scenes/scene_common.hpp"

namespace stockline::dem::scenes {

// What the caller supplies to a scene run.
struct SceneRequest {
  std::filesystem::path out;                                  // the HDF5 result file
  std::optional<std::uint64_t> seed;                          // overrides the config's `seed`
  std::function<core::Provenance(std::uint64_t)> provenance;  // of the result file, given the seed used
  // The base name particle snapshots are written under (empty function: <out stem>_particles beside out);
  // called only when the config asks for snapshots.
  std::function<std::filesystem::path()> snapshot_base;
  // The checkpoint folder of a resumable scene (charging: one set per circle; empty: no checkpoints) and
  // the key a checkpoint must carry to be resumed, given the seed used.
  std::filesystem::path resume;
  std::function<std::string(std::uint64_t)> resume_key;
};

// What a scene run reports: its status and a JSON summary (the scene's headline numbers, units in the keys).
struct SceneOutcome {
  std::uint64_t seed = 0;
  bool snapshots = false;  // the config asked for particle snapshots (RunControl::wants_snapshots)
  std::string status;      // "ok" or the failure status (dem::to_string(RunStatus))
  std::string message;
  nlohmann::json summary = nlohmann::json::object();
};

struct Scene {
  std::string name;         // the config's kind
  std::string description;  // one line
  // Parse (and thereby validate) the whole config, root table included.
  std::function<void(core::Section& root)> validate;
  // Parse, run and write the result file (core::H5Writer); a failed run is a status, not an exception.
  std::function<SceneOutcome(core::Section& root, const SceneRequest& request)> run;
};

// Every scene, in a fixed order.
const std::vector<Scene>& scene_registry();
std::vector<std::string> scene_names();
// The scene called `name`, or nullptr.
const Scene* find_scene(const std::string& name);

}  // namespace stockline::dem::scenes
