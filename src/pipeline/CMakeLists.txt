target_sources(charanim PRIVATE animate.cpp config.cpp report.cpp schedule.cpp)
