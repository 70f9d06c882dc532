find_package(CLI11 2.0 REQUIRED)
# `charanim studio`: cpp-httplib serves the page of web/, embedded by web/embed.cmake.
find_package(PkgConfig REQUIRED)
pkg_check_modules(CPP_HTTPLIB REQUIRED IMPORTED_TARGET cpp-httplib)
set(CHARANIM_WEB_FILES ${PROJECT_SOURCE_DIR}/web/index.html ${PROJECT_SOURCE_DIR}/web/studio.js
                       ${PROJECT_SOURCE_DIR}/web/studio.css)
string(JOIN "|" CHARANIM_WEB_LIST ${CHARANIM_WEB_FILES})  # '|': a ';' would split the argument
set(CHARANIM_WEB_CPP ${CMAKE_CURRENT_BINARY_DIR}/studio_assets.cpp)
add_custom_command(OUTPUT ${CHARANIM_WEB_CPP}
  COMMAND ${CMAKE_COMMAND} "-DINPUTS=${CHARANIM_WEB_LIST}" -DOUTPUT=${CHARANIM_WEB_CPP}
          -P ${PROJECT_SOURCE_DIR}/web/embed.cmake
  DEPENDS ${CHARANIM_WEB_FILES} ${PROJECT_SOURCE_DIR}/web/embed.cmake
  COMMENT "Embedding the studio's page (web/)" VERBATIM)
add_executable(charanim_cli main.cpp animate_command.cpp compare_command.cpp extract_command.cpp
               inspect_command.cpp progress_bar.cpp shared_flags.cpp)
target_sources(charanim_cli PRIVATE studio_command.cpp studio_inspect.cpp studio_jobs.cpp
               studio_server.cpp ${CHARANIM_WEB_CPP})
target_include_directories(charanim_cli PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
set_target_properties(charanim_cli PROPERTIES OUTPUT_NAME charanim
                      RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})
target_link_libraries(charanim_cli PRIVATE charanim::charanim CLI11::CLI11 nlohmann_json::nlohmann_json
                      PkgConfig::CPP_HTTPLIB)
charanim_sanitizer_defaults(charanim_cli)
# The man page is generated from the --help text: `cmake --build BUILD --target charanim_manpage`
# rewrites docs/charanim.1 (committed, so it can be read without building).
add_custom_target(charanim_manpage
  COMMAND ${CMAKE_COMMAND} -DCHARANIM=$<TARGET_FILE:charanim_cli>
          -DOUTPUT=${PROJECT_SOURCE_DIR}/docs/charanim.1 -DVERSION=${PROJECT_VERSION}
          -P ${PROJECT_SOURCE_DIR}/cmake/CharanimManPage.cmake
  DEPENDS charanim_cli
  COMMENT "Writing docs/charanim.1 from charanim --help")
