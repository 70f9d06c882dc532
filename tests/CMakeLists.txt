find_package(GTest REQUIRED)
include(GoogleTest)

# The bundled example picture (README command 1): a drawn cartoon from the Magick Vector Graphics
# in examples/, the character on a transparent layer (its alpha is the true matte) laid over its
# background. A second test picture is derived from ImageMagick's built-in `wizard:` image.
find_program(CHARANIM_CONVERT convert)
set(CHARANIM_WIZARD ${PROJECT_BINARY_DIR}/example/wizard.png)
if(CHARANIM_CONVERT)
  add_custom_command(OUTPUT ${CHARANIM_WIZARD}
    COMMAND ${CMAKE_COMMAND} -E make_directory ${PROJECT_BINARY_DIR}/example
    COMMAND ${CHARANIM_CONVERT} wizard: -strip PNG24:${CHARANIM_WIZARD}
    COMMENT "Deriving a test picture from ImageMagick's wizard:")
  set(CHARANIM_CARTOON ${PROJECT_BINARY_DIR}/example/cartoon.png)
  set(CHARANIM_CARTOON_LAYER ${PROJECT_BINARY_DIR}/example/cartoon_character.png)
  set(CHARANIM_CARTOON_BG ${PROJECT_BINARY_DIR}/example/cartoon_background.png)
  add_custom_command(OUTPUT ${CHARANIM_CARTOON} ${CHARANIM_CARTOON_LAYER}
    COMMAND ${CMAKE_COMMAND} -E make_directory ${PROJECT_BINARY_DIR}/example
    COMMAND ${CHARANIM_CONVERT} -background none -size 480x480
            MVG:${PROJECT_SOURCE_DIR}/examples/cartoon_character.mvg PNG32:${CHARANIM_CARTOON_LAYER}
    COMMAND ${CHARANIM_CONVERT} -size 480x480
            MVG:${PROJECT_SOURCE_DIR}/examples/cartoon_background.mvg PNG24:${CHARANIM_CARTOON_BG}
    COMMAND ${CHARANIM_CONVERT} ${CHARANIM_CARTOON_BG} ${CHARANIM_CARTOON_LAYER} -composite
            -strip PNG24:${CHARANIM_CARTOON}
    DEPENDS ${PROJECT_SOURCE_DIR}/examples/cartoon_character.mvg
            ${PROJECT_SOURCE_DIR}/examples/cartoon_background.mvg
    COMMENT "Drawing the example picture from examples/*.mvg")
  add_custom_target(charanim_example ALL DEPENDS ${CHARANIM_CARTOON} ${CHARANIM_WIZARD})
endif()

add_executable(charanim_tests)
target_sources(charanim_tests PRIVATE support/test_support.cpp support/bad_inputs.cpp)
foreach(stage core io extract contour face correspond regression warp render pipeline)
  add_subdirectory(unit/${stage})
endforeach()
add_subdirectory(e2e)
target_include_directories(charanim_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(charanim_tests PRIVATE charanim::charanim GTest::gtest GTest::gtest_main
                      nlohmann_json::nlohmann_json
                      opencv_imgcodecs GIF::GIF PNG::PNG JPEG::JPEG ZLIB::ZLIB charanim_heif)
target_compile_definitions(charanim_tests PRIVATE
  CHARANIM_SHARED_DATA="${PROJECT_SOURCE_DIR}/../shared/data"
  CHARANIM_EXAMPLE_PICTURE="${PROJECT_BINARY_DIR}/example/cartoon.png"
  CHARANIM_WIZARD_PICTURE="${CHARANIM_WIZARD}"
  CHARANIM_CARTOON_PICTURE="${PROJECT_BINARY_DIR}/example/cartoon.png"
  CHARANIM_CARTOON_LAYER="${PROJECT_BINARY_DIR}/example/cartoon_character.png"
  CHARANIM_CLI_PATH="$<TARGET_FILE:charanim_cli>")
add_dependencies(charanim_tests charanim_cli)
charanim_sanitizer_defaults(charanim_tests TEST_CODE)
if(TARGET charanim_example)
  add_dependencies(charanim_tests charanim_example)
endif()
gtest_discover_tests(charanim_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)

option(CHARANIM_BROWSER_TEST "Test charanim studio's page in headless Chromium" ON)
if(CHARANIM_BROWSER_TEST)
  add_subdirectory(browser)
endif()

# Checks of the source tree: no function in src/ or apps/ over 100 lines unless allowed with a
# reason; every options field in the config's field lists; every key --save-config writes
# documented in docs/config.md.
find_package(Python3 COMPONENTS Interpreter)
if(Python3_Interpreter_FOUND)
  add_test(NAME check_function_length
           COMMAND ${Python3_EXECUTABLE} ${PROJECT_SOURCE_DIR}/scripts/check_function_length.py
                   ${PROJECT_SOURCE_DIR})
  add_test(NAME check_config_fields
           COMMAND ${Python3_EXECUTABLE} ${PROJECT_SOURCE_DIR}/scripts/check_config_fields.py)
  add_test(NAME check_config_docs
           COMMAND ${Python3_EXECUTABLE} ${PROJECT_SOURCE_DIR}/scripts/check_config_fields.py
                   --docs $<TARGET_FILE:charanim_cli>)
endif()

# The Python module's pytest suite (tests/python/).
if(TARGET charanim_python)
  add_subdirectory(python)
endif()
