target_sources(charanim_tests PRIVATE erbf_test.cpp)
