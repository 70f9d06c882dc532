target_sources(charanim PRIVATE fold_guard.cpp inverse_map.cpp)
