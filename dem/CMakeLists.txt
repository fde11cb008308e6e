# dem/: the DEM engine (stockline::dem). The scenes and monitors (dem/src/scenes, dem/src/monitors) are
# picked up by glob so that their owner can add files without editing this list.
file(GLOB STOCKLINE_DEM_SCENE_SOURCES CONFIGURE_DEPENDS
  ${CMAKE_CURRENT_SOURCE_DIR}/src/scenes/*.cpp ${CMAKE_CURRENT_SOURCE_DIR}/src/monitors/*.cpp)
stockline_module(dem
  SOURCES src/material.cpp src/particles.cpp src/walls.cpp src/insertion.cpp src/simulation.cpp
          src/neighbour_list.cpp src/force_kernel.cpp src/wall_runtime.cpp src/periodic.cpp src/placement.cpp
          src/integrator.cpp src/active_set.cpp src/checkpoint.cpp src/heap_benchmark.cpp ${STOCKLINE_DEM_SCENE_SOURCES}
  DEPS stockline::core Eigen3::Eigen OpenMP::OpenMP_CXX)
target_include_directories(stockline_dem PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
# The force kernel's contact batch loop (force_kernel.cpp, the only file with flags of its own) vectorises only when GCC may compute both sides of a select: the
# engine never reads errno from the math library (-fno-math-errno) nor the floating-point exception flags
# (-fno-trapping-math). Neither changes a computed value (no reassociation, no fast-math).
set_source_files_properties(src/force_kernel.cpp PROPERTIES COMPILE_OPTIONS "-fno-math-errno;-fno-trapping-math")
if(STOCKLINE_NATIVE AND STOCKLINE_HAVE_MARCH_NATIVE)
  # Measured on the settled 20 000-particle heap (docs/benchmarks-dem.md): the contact batch is 1.2x faster
  # than one contact at a time with AVX-512, and 0.9x with the default SSE2.
  # -ffp-contract=off: no fused multiply-adds, so the arithmetic is the same as the portable build's (the mesh
  # contact classification at a shared edge relies on exact zeros: with FMA a sphere resting on the diagonal
  # of two coplanar triangles touched both faces, tests/dem/test_stability.cpp MeshEdgesAndVertices).
  target_compile_options(stockline_dem PRIVATE -march=native -ffp-contract=off)
endif()
