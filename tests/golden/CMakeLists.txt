# Golden tests: whole states and results compared bit for bit with files made before a refactor
# (tests/golden/README.md). Label `golden`; part of the default suite.
add_executable(h5_same h5_same.cpp)
target_link_libraries(h5_same PRIVATE stockline::hdf5 stockline::warnings)
set(_golden_cases)
set(_engine none)
if("dem" IN_LIST STOCKLINE_MODULES)
  add_executable(golden_engine golden_engine.cpp)
  target_link_libraries(golden_engine PRIVATE stockline::dem stockline::warnings)
  list(APPEND _golden_cases engine-pour-1t engine-pour-2t engine-settled-2t engine-dense-1t engine-dense-2t
       engine-active-1t engine-active-2t charging-periodic)
  set(_engine $<TARGET_FILE:golden_engine>)
endif()
if("growth" IN_LIST STOCKLINE_MODULES)
  list(APPEND _golden_cases growth validate)
endif()
if("fit" IN_LIST STOCKLINE_MODULES)
  list(APPEND _golden_cases refit)
endif()
foreach(c ${_golden_cases})
  add_test(NAME golden.${c}
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/golden.sh ${c} $<TARGET_FILE:stockline> ${_engine}
                   $<TARGET_FILE:h5_same>)
  set_tests_properties(golden.${c} PROPERTIES LABELS golden TIMEOUT 600)
  # A 2-thread case gets both cores of a `ctest -j2` run: beside another test its threads wait for each
  # other at every step (the dense scene took 64 s instead of 1.4 s).
  if(c MATCHES "-2t$" OR c STREQUAL "charging-periodic")
    set_tests_properties(golden.${c} PROPERTIES PROCESSORS 2)
  endif()
endforeach()
# Regenerate every stored file: cmake --build --preset release --target golden-regenerate
add_custom_target(golden-regenerate
  COMMAND ${CMAKE_COMMAND} -E echo "regenerating tests/golden/data"
  VERBATIM)
foreach(c ${_golden_cases})
  add_custom_command(TARGET golden-regenerate POST_BUILD
    COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/golden.sh ${c} $<TARGET_FILE:stockline> ${_engine}
            $<TARGET_FILE:h5_same> --regenerate
    VERBATIM)
endforeach()
