target_sources(charanim_tests PRIVATE extract_test.cpp)
