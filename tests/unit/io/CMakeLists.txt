target_sources(charanim_tests PRIVATE animation_writer_test.cpp atomic_file_test.cpp image_io_test.cpp
               mp4_writer_test.cpp phone_pictures_test.cpp sprite_sheet_writer_test.cpp
               webp_writer_test.cpp handles_test.cpp)
# The writer tests decode with the formats' own libraries (libwebpdemux, libavformat/libavcodec).
target_link_libraries(charanim_tests PRIVATE charanim_webp charanim_ffmpeg)
# The phone-picture tests write TIFF orientation with libtiff and check colours against lcms2.
find_package(TIFF REQUIRED)
target_link_libraries(charanim_tests PRIVATE TIFF::TIFF charanim_lcms2)
