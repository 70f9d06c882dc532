target_sources(charanim_tests PRIVATE extract_test.cpp chan_vese_test.cpp)
