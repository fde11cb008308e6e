# dem/: the DEM engine (stockline::dem). The scenes and monitors (dem/src/scenes, dem/src/monitors) are
# picked up by glob so that their owner can add files without editing this list.
file(GLOB STOCKLINE_DEM_SCENE_SOURCES CONFIGURE_DEPENDS
  ${CMAKE_CURRENT_SOURCE_DIR}/src/scenes/*.cpp ${CMAKE_CURRENT_SOURCE_DIR}/src/monitors/*.cpp)
stockline_module(dem
  SOURCES src/material.cpp src/particles.cpp src/walls.cpp src/insertion.cpp src/simulation.cpp
          src/checkpoint.cpp src/heap_benchmark.cpp ${STOCKLINE_DEM_SCENE_SOURCES}
  DEPS stockline::core Eigen3::Eigen OpenMP::OpenMP_CXX)
target_include_directories(stockline_dem PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
