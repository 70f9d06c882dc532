find_package(benchmark REQUIRED)
# One program per hot path; each runs its baseline in the same binary so results are ratios.
foreach(name render)
  add_executable(${name}_benchmark ${name}_benchmark.cpp)
  target_link_libraries(${name}_benchmark PRIVATE charanim::charanim benchmark::benchmark)
  set_target_properties(${name}_benchmark PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bench)
endforeach()
