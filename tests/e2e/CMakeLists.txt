target_sources(charanim_tests PRIVATE bad_input_test.cpp cli_test.cpp determinism_test.cpp formats_test.cpp
               interrupt_test.cpp)
target_sources(charanim_tests PRIVATE compare_test.cpp)
# `charanim studio` through its HTTP API (cpp-httplib's client).
find_package(PkgConfig REQUIRED)
pkg_check_modules(CPP_HTTPLIB REQUIRED IMPORTED_TARGET cpp-httplib)
target_sources(charanim_tests PRIVATE studio_test.cpp)
target_link_libraries(charanim_tests PRIVATE PkgConfig::CPP_HTTPLIB)
