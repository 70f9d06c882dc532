target_sources(charanim PRIVATE animate.cpp report.cpp schedule.cpp)
