# One helper registers every test program: stockline_test(NAME SOURCES ... LIBS ... LABELS ...)
# Each GoogleTest case becomes a CTest test carrying the labels (unit, physics, stability, published, slow).
function(stockline_test name)
  cmake_parse_arguments(T "" "TIMEOUT" "SOURCES;LIBS;LABELS" ${ARGN})
  if(NOT T_TIMEOUT)
    set(T_TIMEOUT 600)
  endif()
  add_executable(${name} ${T_SOURCES})
  target_link_libraries(${name} PRIVATE ${T_LIBS} GTest::gtest GTest::gtest_main GTest::gmock stockline::warnings)
  target_compile_definitions(${name} PRIVATE
    STOCKLINE_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    STOCKLINE_BINARY="$<TARGET_FILE:stockline>")
  add_dependencies(${name} stockline)
  gtest_discover_tests(${name} DISCOVERY_MODE PRE_TEST DISCOVERY_TIMEOUT 120
    PROPERTIES LABELS "${T_LABELS}" TIMEOUT ${T_TIMEOUT})
endfunction()

foreach(module core cli dem dem_scenes calibrate fit growth design golden format robustness)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${module}/CMakeLists.txt AND (module STREQUAL "cli" OR module STREQUAL "golden" OR module STREQUAL "format" OR module STREQUAL "robustness" OR module IN_LIST STOCKLINE_MODULES
     OR (module STREQUAL "dem_scenes" AND "dem" IN_LIST STOCKLINE_MODULES)))
    add_subdirectory(${module})
  endif()
endforeach()
