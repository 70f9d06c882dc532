# libFuzzer targets (CHARANIM_FUZZ=ON, clang): scripts/fuzz.sh builds them, writes the seed
# corpora with charanim_fuzz_seeds and runs each target for a given time.
find_package(GIF 5 REQUIRED)
find_package(JPEG REQUIRED)
find_package(PNG REQUIRED)
find_package(ZLIB REQUIRED)

foreach(name image json animate)
  add_executable(charanim_fuzz_${name} ${name}_fuzzer.cpp)
  target_link_libraries(charanim_fuzz_${name} PRIVATE charanim::charanim)
  target_link_options(charanim_fuzz_${name} PRIVATE -fsanitize=fuzzer)
  charanim_sanitizer_defaults(charanim_fuzz_${name})
  set_target_properties(charanim_fuzz_${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/fuzz)
endforeach()

# The seed generator reuses the tests' bad-input corpus (a plain program: no fuzzer main).
add_executable(charanim_fuzz_seeds seeds_main.cpp ${PROJECT_SOURCE_DIR}/tests/support/bad_inputs.cpp)
target_include_directories(charanim_fuzz_seeds PRIVATE ${PROJECT_SOURCE_DIR}/tests)
target_link_libraries(charanim_fuzz_seeds PRIVATE charanim::charanim opencv_imgcodecs GIF::GIF
                      PNG::PNG JPEG::JPEG ZLIB::ZLIB charanim_heif)
charanim_sanitizer_defaults(charanim_fuzz_seeds)
set_target_properties(charanim_fuzz_seeds PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/fuzz)
