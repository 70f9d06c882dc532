find_package(CLI11 2.0 REQUIRED)
add_executable(charanim_cli main.cpp animate_command.cpp extract_command.cpp progress_bar.cpp)
set_target_properties(charanim_cli PROPERTIES OUTPUT_NAME charanim
                      RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})
target_link_libraries(charanim_cli PRIVATE charanim::charanim CLI11::CLI11 nlohmann_json::nlohmann_json)
