target_sources(charanim PRIVATE erbf.cpp)
