find_package(benchmark REQUIRED)
# One program per hot path; each runs its baseline in the same binary so results are ratios.
foreach(name render extract erbf deformer gif)
  add_executable(${name}_benchmark ${name}_benchmark.cpp)
  target_link_libraries(${name}_benchmark PRIVATE charanim::charanim benchmark::benchmark)
  set_target_properties(${name}_benchmark PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bench)
endforeach()
# extract_benchmark and render_benchmark read real pictures from ../shared/data.
target_compile_definitions(render_benchmark PRIVATE CHARANIM_SHARED_DATA="${PROJECT_SOURCE_DIR}/../shared/data")
target_link_libraries(render_benchmark PRIVATE opencv_imgcodecs)
target_compile_definitions(extract_benchmark PRIVATE CHARANIM_SHARED_DATA="${PROJECT_SOURCE_DIR}/../shared/data")
target_link_libraries(extract_benchmark PRIVATE opencv_imgcodecs)
# gif_benchmark encodes a real portrait and times libimagequant's own remap beside the writer.
target_compile_definitions(gif_benchmark PRIVATE CHARANIM_SHARED_DATA="${PROJECT_SOURCE_DIR}/../shared/data")
target_link_libraries(gif_benchmark PRIVATE opencv_imgcodecs charanim_imagequant)
