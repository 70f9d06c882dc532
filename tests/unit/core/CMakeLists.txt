target_sources(charanim_tests PRIVATE image_test.cpp)
