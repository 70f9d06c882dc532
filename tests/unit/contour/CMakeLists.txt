target_sources(charanim_tests PRIVATE contour_test.cpp curvature_test.cpp)
