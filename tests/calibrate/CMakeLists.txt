# Driver tests on the analytic objective (no DEM): convergence within the noise, resume after a kill,
# identifiability, failures as penalties, bad input. The real repose calibration needs dem/.
stockline_test(test_calibrate_driver SOURCES test_driver.cpp LIBS stockline::calibrate LABELS unit)
stockline_test(test_calibrate_cli SOURCES test_cli_calibrate.cpp LIBS stockline::core LABELS unit)
target_include_directories(test_calibrate_cli PRIVATE ${PROJECT_SOURCE_DIR}/tests/cli)
if(TARGET stockline_dem AND EXISTS ${PROJECT_SOURCE_DIR}/dem/include/stockline/dem/scenes/repose.hpp
   AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/test_repose_calibration.cpp)
  # The contact-parameter file and the scene configs that take it (a one-circle charging run, seconds).
  stockline_test(test_contact_file SOURCES test_contact_file.cpp LIBS stockline::calibrate LABELS unit)
  target_include_directories(test_contact_file PRIVATE ${PROJECT_SOURCE_DIR}/tests/cli)
  stockline_test(test_calibrate_repose SOURCES test_repose_calibration.cpp LIBS stockline::calibrate LABELS physics TIMEOUT 900)
  target_include_directories(test_calibrate_repose PRIVATE ${PROJECT_SOURCE_DIR}/tests/cli)
  stockline_test(test_calibrate_repose_slow SOURCES test_repose_calibration.cpp LIBS stockline::calibrate LABELS slow
                 TIMEOUT 36000)
  target_include_directories(test_calibrate_repose_slow PRIVATE ${PROJECT_SOURCE_DIR}/tests/cli)
  target_compile_definitions(test_calibrate_repose_slow PRIVATE STOCKLINE_CALIBRATE_SLOW=1)
endif()
