# design module: charging programs by design. NLopt over the growth model finds the ring program (chute angles,
# circles, masses) whose predicted profile matches a target (docs/design.md). Depends on growth/ and core/,
# never on dem/ (DEM results are read through their HDF5 files).
stockline_module(design
  SOURCES
    src/config.cpp
    src/problem.cpp
    src/designer.cpp
    src/results_io.cpp
  DEPS stockline::growth stockline::core NLopt::nlopt)
