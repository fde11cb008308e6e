stockline_test(test_dem_contact SOURCES test_contact.cpp LIBS stockline::dem LABELS physics)
stockline_test(test_dem_stability SOURCES test_stability.cpp LIBS stockline::dem LABELS stability)
stockline_test(test_dem_engine SOURCES test_engine.cpp LIBS stockline::dem LABELS unit)
stockline_test(test_dem_slow SOURCES test_slow.cpp LIBS stockline::dem LABELS slow)
