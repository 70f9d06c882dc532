target_sources(charanim PRIVATE keypose.cpp silhouette_match.cpp)
