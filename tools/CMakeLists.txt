# Evaluation programs over ../shared/data (C++ tools that link the library).

# evaluate_extraction: runs the built CLI over a folder of pictures + masks (METRICS.md "Extraction").
add_executable(evaluate_extraction evaluate_extraction.cpp)
target_link_libraries(evaluate_extraction PRIVATE opencv_core opencv_imgproc opencv_imgcodecs
                      nlohmann_json::nlohmann_json)
if(TARGET charanim_cli)
  target_compile_definitions(evaluate_extraction PRIVATE CHARANIM_CLI_PATH="$<TARGET_FILE:charanim_cli>")
  add_dependencies(evaluate_extraction charanim_cli)
else()
  target_compile_definitions(evaluate_extraction PRIVATE CHARANIM_CLI_PATH="charanim")
endif()
set_target_properties(evaluate_extraction PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/tools)

