# The Python module's pytest suite, with the module from build/python/ and the pictures the other
# tests use (the test-data folder ../shared/data beside the source tree, the built examples).
add_test(NAME python_module
         COMMAND ${Python3_EXECUTABLE} -m pytest ${CMAKE_CURRENT_SOURCE_DIR} -q -p no:cacheprovider)
set_tests_properties(python_module PROPERTIES
  LABELS python
  TIMEOUT 600
  ENVIRONMENT "PYTHONPATH=${PROJECT_BINARY_DIR}/python;PYTHONDONTWRITEBYTECODE=1;CHARANIM_SHARED_DATA=${PROJECT_SOURCE_DIR}/../shared/data;CHARANIM_CLI=$<TARGET_FILE:charanim_cli>;CHARANIM_EXAMPLE_PICTURE=${PROJECT_BINARY_DIR}/example/cartoon.png;CHARANIM_CARTOON_LAYER=${PROJECT_BINARY_DIR}/example/cartoon_character.png")
