# The studio's page in headless Chromium (Debian's chromium, chromium-driver and python3-selenium,
# run by Debian's own python3, where python3-selenium lives). Not under the sanitizers: the asan
# preset turns CHARANIM_BROWSER_TEST off. The screenshot is left in BUILD/browser/studio.png.
find_program(CHARANIM_DEBIAN_PYTHON python3 PATHS /usr/bin NO_DEFAULT_PATH)
if(NOT CHARANIM_DEBIAN_PYTHON OR NOT CHARANIM_CARTOON)
  message(STATUS "studio browser test: no /usr/bin/python3 or no example picture; not registered")
  return()
endif()
add_test(NAME studio_browser
         COMMAND ${CHARANIM_DEBIAN_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/studio_browser_test.py
                 --charanim $<TARGET_FILE:charanim_cli> --picture ${CHARANIM_CARTOON}
                 --out ${PROJECT_BINARY_DIR}/browser --frames 6)
set_tests_properties(studio_browser PROPERTIES TIMEOUT 300 SKIP_RETURN_CODE 77 LABELS browser)
