target_sources(charanim PRIVATE extract.cpp)
