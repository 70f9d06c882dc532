target_sources(charanim PRIVATE background.cpp frame_renderer.cpp quality.cpp)
