# The Python module `charanim` (pybind11) into build/python/; `cmake --install` puts it into the
# interpreter's site-packages (CHARANIM_PYTHON_INSTALL_DIR, cmake/CharanimPython.cmake).
pybind11_add_module(charanim_python MODULE NO_EXTRAS module.cpp convert.cpp)
set_target_properties(charanim_python PROPERTIES
  OUTPUT_NAME charanim
  LIBRARY_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/python)
target_link_libraries(charanim_python PRIVATE charanim::charanim nlohmann_json::nlohmann_json)
if(CMAKE_CXX_COMPILER_ID MATCHES "GNU|Clang")
  target_compile_options(charanim_python PRIVATE -Wall -Wextra)
  # The library's symbols stay inside the module (no clash with another module's copies).
  target_link_options(charanim_python PRIVATE -Wl,--exclude-libs,ALL)
endif()
install(TARGETS charanim_python LIBRARY DESTINATION ${CHARANIM_PYTHON_INSTALL_DIR})
