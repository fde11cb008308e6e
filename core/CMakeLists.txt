# The version header, rewritten at every build when the git revision changed (cmake/write_version.cmake).
# Written once at configure time too, so that the header exists before the first build.
set(_version_hpp ${CMAKE_CURRENT_BINARY_DIR}/generated/stockline/core/version.hpp)
set(_write_version ${CMAKE_COMMAND} -DSOURCE_DIR=${CMAKE_SOURCE_DIR} -DIN=${CMAKE_CURRENT_SOURCE_DIR}/version.hpp.in
    -DOUT=${_version_hpp} -DPROJECT_VERSION=${PROJECT_VERSION} -P ${CMAKE_SOURCE_DIR}/cmake/write_version.cmake)
execute_process(COMMAND ${_write_version})
add_custom_target(stockline_version COMMAND ${_write_version} BYPRODUCTS ${_version_hpp} VERBATIM)
stockline_module(core
  SOURCES src/config.cpp src/store.cpp src/progress.cpp src/charging_result.cpp src/landing.cpp
          src/contact_file.cpp src/phi0_table_file.cpp src/format.cpp src/angle_law_file.cpp src/chute.cpp
          src/random.cpp src/signature.cpp
  DEPS tomlplusplus::tomlplusplus stockline::hdf5 nlohmann_json::nlohmann_json)
target_include_directories(stockline_core PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/generated)
add_dependencies(stockline_core stockline_version)
