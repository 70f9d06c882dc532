target_sources(charanim_tests PRIVATE contour_test.cpp)
