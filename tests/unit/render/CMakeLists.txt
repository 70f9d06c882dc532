target_sources(charanim_tests PRIVATE quality_test.cpp)
