target_sources(charanim_tests PRIVATE cli_test.cpp formats_test.cpp)
