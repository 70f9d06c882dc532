include(GNUInstallDirs)
include(CMakePackageConfigHelpers)

install(TARGETS charanim EXPORT charanimTargets
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
        LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
        INCLUDES DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(DIRECTORY include/charanim DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}
        FILES_MATCHING PATTERN "*.hpp")
install(FILES ${PROJECT_BINARY_DIR}/include/charanim/version.hpp
        DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/charanim)
install(EXPORT charanimTargets NAMESPACE charanim::
        DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/charanim)
configure_package_config_file(cmake/charanimConfig.cmake.in
  ${PROJECT_BINARY_DIR}/charanimConfig.cmake
  INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/charanim)
write_basic_package_version_file(${PROJECT_BINARY_DIR}/charanimConfigVersion.cmake
  COMPATIBILITY SameMinorVersion)
install(FILES ${PROJECT_BINARY_DIR}/charanimConfig.cmake
              ${PROJECT_BINARY_DIR}/charanimConfigVersion.cmake
              cmake/CharanimDependencies.cmake
        DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/charanim)
if(CHARANIM_BUILD_APPS)
  install(TARGETS charanim_cli RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
endif()
