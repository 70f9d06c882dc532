target_sources(charanim PRIVATE
  animation_writer.cpp
  atomic_file.cpp
  gif_writer.cpp
  image_io.cpp
  png_frames_writer.cpp)
