target_sources(charanim PRIVATE landmarks.cpp)
