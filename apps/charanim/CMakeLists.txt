find_package(CLI11 2.0 REQUIRED)
add_executable(charanim_cli main.cpp animate_command.cpp compare_command.cpp extract_command.cpp
               inspect_command.cpp progress_bar.cpp shared_flags.cpp)
set_target_properties(charanim_cli PROPERTIES OUTPUT_NAME charanim
                      RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})
target_link_libraries(charanim_cli PRIVATE charanim::charanim CLI11::CLI11 nlohmann_json::nlohmann_json)
charanim_sanitizer_defaults(charanim_cli)
# The man page is generated from the --help text: `cmake --build BUILD --target charanim_manpage`
# rewrites docs/charanim.1 (committed, so it can be read without building).
add_custom_target(charanim_manpage
  COMMAND ${CMAKE_COMMAND} -DCHARANIM=$<TARGET_FILE:charanim_cli>
          -DOUTPUT=${PROJECT_SOURCE_DIR}/docs/charanim.1 -DVERSION=${PROJECT_VERSION}
          -P ${PROJECT_SOURCE_DIR}/cmake/CharanimManPage.cmake
  DEPENDS charanim_cli
  COMMENT "Writing docs/charanim.1 from charanim --help")
