configure_file(version.hpp.in ${CMAKE_CURRENT_BINARY_DIR}/generated/stockline/core/version.hpp @ONLY)
stockline_module(core
  SOURCES src/config.cpp src/store.cpp src/progress.cpp src/charging_result.cpp src/landing.cpp
          src/contact_file.cpp src/phi0_table_file.cpp src/format.cpp src/angle_law_file.cpp src/chute.cpp
          src/random.cpp src/signature.cpp
  DEPS tomlplusplus::tomlplusplus stockline::hdf5 nlohmann_json::nlohmann_json)
target_include_directories(stockline_core PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/generated)
