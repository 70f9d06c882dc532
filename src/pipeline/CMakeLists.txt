target_sources(charanim PRIVATE animate.cpp compare.cpp config.cpp face_reader.cpp fields.cpp handle_pose.cpp inspect.cpp memory_budget.cpp prepare.cpp report.cpp
               schedule.cpp)
# A picture in memory (the Python module's way in) and the extract report.
target_sources(charanim PRIVATE animate_image.cpp extract_report.cpp)
