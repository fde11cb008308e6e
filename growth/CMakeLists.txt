# growth module: chute + free-fall trajectories, self-adaption stock-line growth, baselines, volume-ratio
# error (Wu et al. 2024, Sections 3-4). Depends on core only (reads DEM results through HDF5, never dem/).
stockline_module(growth
  SOURCES
    src/angle_laws.cpp
    src/stock_line.cpp
    src/trajectory.cpp
    src/growth_model.cpp
    src/volume_error.cpp
    src/growth_config.cpp
    src/results_io.cpp
    src/validation.cpp
  DEPS stockline::core Eigen3::Eigen)
