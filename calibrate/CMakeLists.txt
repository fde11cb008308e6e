# calibrate/: the calibration driver (NLopt over an Objective, evaluation history, sensitivity scan).
# stockline::calibrate_core has no DEM dependency (driver, history, analytic objective, settings), so the
# driver and its tests build without dem/. stockline::calibrate adds the config front end and, when
# dem/ is built, the repose-test objective adapter.
stockline_module(calibrate_core
  SOURCES src/driver.cpp src/history.cpp src/analytic_objective.cpp src/settings.cpp
  DEPS stockline::core NLopt::nlopt OpenMP::OpenMP_CXX Threads::Threads)

if(TARGET stockline_dem AND EXISTS ${CMAKE_SOURCE_DIR}/dem/include/stockline/dem/scenes/repose.hpp)
  stockline_module(calibrate SOURCES src/problem.cpp src/repose_objective.cpp
    DEPS stockline::calibrate_core stockline::dem)
  target_compile_definitions(stockline_calibrate PUBLIC STOCKLINE_CALIBRATE_WITH_DEM=1)
else()
  stockline_module(calibrate SOURCES src/problem.cpp DEPS stockline::calibrate_core)
  target_compile_definitions(stockline_calibrate PUBLIC STOCKLINE_CALIBRATE_WITH_DEM=0)
endif()
