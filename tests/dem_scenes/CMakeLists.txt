# DEM scenes and monitors (issue 4). Built only when dem/ is.
stockline_test(test_dem_monitors SOURCES test_monitors.cpp LIBS stockline::dem LABELS unit)
