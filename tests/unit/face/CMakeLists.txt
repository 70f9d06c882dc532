target_sources(charanim_tests PRIVATE landmarks_test.cpp)
