target_sources(charanim_tests PRIVATE schedule_test.cpp)
