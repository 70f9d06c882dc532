target_sources(charanim PRIVATE inverse_map.cpp)
