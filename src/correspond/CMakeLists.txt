target_sources(charanim PRIVATE keypose.cpp silhouette_match.cpp)
target_sources(charanim PRIVATE tchebichef.cpp feature_blocks.cpp block_matching.cpp)
