target_sources(charanim_tests PRIVATE extract_test.cpp chan_vese_test.cpp grabcut_refine_test.cpp
                                     character_regions_test.cpp
                                     edge_proposals_test.cpp)
