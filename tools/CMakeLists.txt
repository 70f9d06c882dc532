# Evaluation programs over ../shared/data (C++ tools that link the library).

# evaluate_extraction: runs the built CLI over a folder of pictures + masks (METRICS.md "Extraction").
add_executable(evaluate_extraction evaluate_extraction.cpp)
target_link_libraries(evaluate_extraction PRIVATE opencv_core opencv_imgproc opencv_imgcodecs
                      nlohmann_json::nlohmann_json)
if(TARGET charanim_cli)
  target_compile_definitions(evaluate_extraction PRIVATE CHARANIM_CLI_PATH="$<TARGET_FILE:charanim_cli>")
  add_dependencies(evaluate_extraction charanim_cli)
else()
  target_compile_definitions(evaluate_extraction PRIVATE CHARANIM_CLI_PATH="charanim")
endif()
set_target_properties(evaluate_extraction PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/tools)

# evaluate_correspondence: anchor error against true flow (twopose/) and mirror-mode anchor checks.
add_executable(evaluate_correspondence evaluate_correspondence.cpp)
target_link_libraries(evaluate_correspondence PRIVATE charanim::charanim opencv_imgcodecs)
target_compile_definitions(evaluate_correspondence PRIVATE
  CHARANIM_SHARED_DATA="${PROJECT_SOURCE_DIR}/../shared/data")
set_target_properties(evaluate_correspondence PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/tools)

# gif_quality: PSNR of charanim's GIFs against the rendered frames and size against FFmpeg's
# two-pass palettegen/paletteuse GIF (needs the ffmpeg program).
add_executable(gif_quality gif_quality.cpp)
target_link_libraries(gif_quality PRIVATE charanim::charanim opencv_imgcodecs GIF::GIF
                      nlohmann_json::nlohmann_json)
target_include_directories(gif_quality PRIVATE ${PROJECT_SOURCE_DIR}/tests)
target_compile_definitions(gif_quality PRIVATE
  CHARANIM_SHARED_DATA="${PROJECT_SOURCE_DIR}/../shared/data")
set_target_properties(gif_quality PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/tools)

# erbf_twopose: rms of ERBF vs RBF fits on the contour anchors of twopose/ (METRICS.md "Fit").
add_executable(erbf_twopose erbf_twopose.cpp)
target_link_libraries(erbf_twopose PRIVATE charanim::charanim opencv_imgcodecs)
target_compile_definitions(erbf_twopose PRIVATE
  CHARANIM_SHARED_DATA="${PROJECT_SOURCE_DIR}/../shared/data")
set_target_properties(erbf_twopose PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/tools)

# evaluate_animation: mirror-mode deformation figures (portraits/, composites/; ERBF vs RBF) and
# two-picture EPE of --flow-out against the true flow beside DIS (twopose/), METRICS.md "Deformation".
add_executable(evaluate_animation evaluate_animation.cpp)
target_link_libraries(evaluate_animation PRIVATE charanim::charanim opencv_imgcodecs opencv_video)
target_compile_definitions(evaluate_animation PRIVATE
  CHARANIM_SHARED_DATA="${PROJECT_SOURCE_DIR}/../shared/data")
set_target_properties(evaluate_animation PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/tools)

# evaluate: docs/evaluation.md (extraction IoU via evaluate_extraction, two-pose EPE / L1 beside
# DIS and mirror-mode figures per deformer via compare_deformers, stage timings); run by
# scripts/evaluate.sh.
add_executable(evaluate evaluate.cpp)
target_link_libraries(evaluate PRIVATE charanim::charanim)
add_dependencies(evaluate evaluate_extraction)
set_target_properties(evaluate PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/tools)

# The evaluation tool stops on ground truth that does not fit its picture (one line, exit 3)
# instead of scoring it.
find_program(CHARANIM_TOOLS_CONVERT convert)
if(CHARANIM_BUILD_TESTS AND CHARANIM_TOOLS_CONVERT)
  add_test(NAME Tools.EvaluateExtractionRejectsAMaskOfTheWrongSize
    COMMAND bash -c [=[
d=$(mktemp -d) && "$1" -size 40x30 xc:red "$d/a.png" && "$1" -size 10x10 xc:white "$d/a.mask.png" || exit 1
"$2" "$d" --no-peer >/dev/null 2>"$d/err"; rc=$?
grep -q '^evaluate_extraction: a.mask.png is 10x10 but its picture is 40x30$' "$d/err" && [ "$rc" = 3 ]; ok=$?
cat "$d/err"; rm -rf "$d"; exit $ok]=] _ ${CHARANIM_TOOLS_CONVERT} $<TARGET_FILE:evaluate_extraction>)
endif()

# evaluate_faces: the face metrics of METRICS.md "Faces" on the rendered frames of
# `charanim animate`, read by dlib's detector and 68-point predictor directly (not the library's
# face stage, so that it stays an independent reader).
add_executable(evaluate_faces evaluate_faces.cpp)
target_link_libraries(evaluate_faces PRIVATE opencv_core opencv_imgproc opencv_imgcodecs
                      nlohmann_json::nlohmann_json dlib::dlib)
if(TARGET charanim_cli)
  target_compile_definitions(evaluate_faces PRIVATE CHARANIM_CLI_PATH="$<TARGET_FILE:charanim_cli>")
  add_dependencies(evaluate_faces charanim_cli)
else()
  target_compile_definitions(evaluate_faces PRIVATE CHARANIM_CLI_PATH="charanim")
endif()
set_target_properties(evaluate_faces PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/tools)
