target_sources(charanim PRIVATE
  animation_writer.cpp
  atomic_file.cpp
  colour_profile.cpp
  gif_reader.cpp
  gif_writer.cpp
  handles.cpp
  heif_reader.cpp
  image_io.cpp
  mp4_writer.cpp
  picture_metadata.cpp
  png_frames_writer.cpp
  sprite_sheet_writer.cpp
  webp_writer.cpp)
# Writers' and decoders' own libraries (found in cmake/CharanimDependencies.cmake).
target_link_libraries(charanim PRIVATE charanim_ffmpeg PNG::PNG JPEG::JPEG charanim_lcms2 charanim_heif)
