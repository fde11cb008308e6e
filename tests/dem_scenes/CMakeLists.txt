# DEM scenes and monitors (issue 4). Built only when dem/ is.
stockline_test(test_dem_monitors SOURCES test_monitors.cpp LIBS stockline::dem LABELS unit)
stockline_test(test_dem_scene_configs SOURCES test_scene_configs.cpp LIBS stockline::dem LABELS unit)
stockline_test(test_dem_scenes SOURCES test_scenes.cpp LIBS stockline::core LABELS physics TIMEOUT 300)
stockline_test(test_dem_snapshots SOURCES test_snapshots.cpp LIBS stockline::dem LABELS physics TIMEOUT 300)
target_include_directories(test_dem_snapshots PRIVATE ${PROJECT_SOURCE_DIR}/dem/src)
