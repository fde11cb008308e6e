# DEM scenes and monitors. Built only when dem/ is.
stockline_test(test_dem_monitors SOURCES test_monitors.cpp LIBS stockline::dem LABELS unit)
stockline_test(test_dem_scene_configs SOURCES test_scene_configs.cpp LIBS stockline::dem LABELS unit)
stockline_test(test_dem_scenes SOURCES test_scenes.cpp LIBS stockline::core LABELS physics TIMEOUT 300)
# h5_same (tests/golden) compares a charging run that stopped early with a run asked for fewer circles.
target_compile_definitions(test_dem_scenes PRIVATE STOCKLINE_H5_SAME="$<TARGET_FILE:h5_same>")
add_dependencies(test_dem_scenes h5_same)
stockline_test(test_dem_snapshots SOURCES test_snapshots.cpp LIBS stockline::dem LABELS physics TIMEOUT 300)
target_include_directories(test_dem_snapshots PRIVATE ${PROJECT_SOURCE_DIR}/dem/src)
# ParaView itself opens the snapshot collection (only where pvpython is installed: Debian python3-paraview).
find_program(STOCKLINE_PVPYTHON pvpython)
if(STOCKLINE_PVPYTHON)
  add_test(NAME paraview.reads_snapshots
           COMMAND ${STOCKLINE_PVPYTHON} --force-offscreen-rendering
                   ${CMAKE_CURRENT_SOURCE_DIR}/paraview_reads_snapshots.py $<TARGET_FILE:stockline>
                   ${CMAKE_CURRENT_SOURCE_DIR}/data/tiny-charging.toml ${CMAKE_CURRENT_BINARY_DIR}/paraview-check)
  set_tests_properties(paraview.reads_snapshots PROPERTIES LABELS physics TIMEOUT 300)
endif()
