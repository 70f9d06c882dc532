target_sources(charanim PRIVATE correspondence.cpp keypose.cpp moving_part.cpp)
target_sources(charanim PRIVATE tchebichef.cpp feature_blocks.cpp block_matching.cpp)
