# The Python module `charanim` (python/, pybind11): built where pybind11, an interpreter with its
# headers (Debian's python3-dev) and numpy are found. Sets CHARANIM_PYTHON_FOUND, the install
# folder CHARANIM_PYTHON_INSTALL_DIR and, through find_package, Python3_EXECUTABLE.
#
# The interpreter: Python3_EXECUTABLE when given, else the first python3 on PATH that imports
# numpy, else the system's (/usr/bin/python3, the one Debian's python3-numpy installs for). The
# module loads in any interpreter of the same minor version; numpy is needed at run time only.
option(CHARANIM_PYTHON
       "Build the Python module charanim where pybind11, Python 3's headers and numpy are found" ON)
set(CHARANIM_PYTHON_FOUND OFF)
if(NOT CHARANIM_PYTHON)
  return()
endif()

function(charanim_python_with_numpy out)
  find_program(_charanim_path_python NAMES python3 NO_CACHE)
  foreach(candidate IN ITEMS ${_charanim_path_python} /usr/bin/python3)
    if(EXISTS "${candidate}")
      execute_process(COMMAND "${candidate}" -c "import numpy" RESULT_VARIABLE status
                      OUTPUT_QUIET ERROR_QUIET)
      if(status EQUAL 0)
        set(${out} "${candidate}" PARENT_SCOPE)
        return()
      endif()
    endif()
  endforeach()
endfunction()

if(NOT Python3_EXECUTABLE)
  charanim_python_with_numpy(_charanim_python)
  if(_charanim_python)
    set(Python3_EXECUTABLE "${_charanim_python}" CACHE FILEPATH "Python 3 interpreter")
  endif()
endif()
find_package(Python3 3.8 COMPONENTS Interpreter Development.Module NumPy)
if(Python3_FOUND)
  find_package(pybind11 2.6 CONFIG QUIET)  # after Python3: pybind11 uses that interpreter
endif()
if(NOT Python3_FOUND OR NOT pybind11_FOUND)
  message(STATUS "charanim: no Python module (needs pybind11-dev, python3-dev and python3-numpy; "
                 "scripts/setup.sh installs them)")
  return()
endif()
set(CHARANIM_PYTHON_FOUND ON)

# The interpreter's own folder for installed packages (sysconfig's platlib, where pip installs),
# relative to the install prefix when it lies under it, so that `cmake --install --prefix DIR`
# stays within DIR.
if(NOT CHARANIM_PYTHON_INSTALL_DIR)
  execute_process(COMMAND "${Python3_EXECUTABLE}" -c
                          "import sysconfig; print(sysconfig.get_path('platlib'))"
                  OUTPUT_VARIABLE _charanim_platlib OUTPUT_STRIP_TRAILING_WHITESPACE)
  cmake_path(IS_PREFIX CMAKE_INSTALL_PREFIX "${_charanim_platlib}" NORMALIZE _charanim_under)
  if(_charanim_under)
    cmake_path(RELATIVE_PATH _charanim_platlib BASE_DIRECTORY "${CMAKE_INSTALL_PREFIX}")
  endif()
  set(CHARANIM_PYTHON_INSTALL_DIR "${_charanim_platlib}" CACHE PATH
      "Where `cmake --install` puts the Python module (relative: under the install prefix)")
endif()
message(STATUS "charanim: Python module for ${Python3_EXECUTABLE} (${Python3_VERSION}), "
               "installed into ${CHARANIM_PYTHON_INSTALL_DIR}")
