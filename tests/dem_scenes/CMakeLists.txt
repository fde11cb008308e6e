# DEM scenes and monitors (issue 4). Built only when dem/ is.
stockline_test(test_dem_monitors SOURCES test_monitors.cpp LIBS stockline::dem LABELS unit)
stockline_test(test_dem_scene_configs SOURCES test_scene_configs.cpp LIBS stockline::dem LABELS unit)
stockline_test(test_dem_scenes SOURCES test_scenes.cpp LIBS stockline::core LABELS physics TIMEOUT 300)
