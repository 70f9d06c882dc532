target_sources(charanim PRIVATE contour.cpp curvature.cpp)
