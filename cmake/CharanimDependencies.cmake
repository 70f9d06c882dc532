# Every dependency comes from a Debian package (scripts/setup.sh installs them).
find_package(OpenCV 4.5 REQUIRED COMPONENTS core imgproc imgcodecs photo video objdetect saliency ximgproc xphoto)
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(Ceres 2.0 REQUIRED)
find_package(nlohmann_json 3.10 REQUIRED)
find_package(GIF 5 REQUIRED)
find_package(ZLIB REQUIRED)
find_package(PkgConfig REQUIRED)
# libimagequant ships a pkg-config file only; wrap it in a stable target name.
pkg_check_modules(CHARANIM_LIQ REQUIRED IMPORTED_TARGET imagequant)
pkg_check_modules(CHARANIM_WEBP REQUIRED IMPORTED_TARGET libwebp libwebpmux libwebpdemux)
# MP4: H.264 through the FFmpeg libraries; PNG sprite sheets stream rows through libpng.
pkg_check_modules(CHARANIM_FFMPEG REQUIRED IMPORTED_TARGET libavformat libavcodec libswscale libavutil)
# GrabCut's max-flow: Boykov & Kolmogorov's maxflow 3 (its tree reuse between iterations).
pkg_check_modules(CHARANIM_MAXFLOW REQUIRED IMPORTED_TARGET maxflow)
find_package(PNG REQUIRED)
# Pictures: PNG and JPEG are decoded with libpng and libjpeg directly (src/io/image_io.cpp).
find_package(JPEG REQUIRED)
if(NOT TARGET charanim_imagequant)
  add_library(charanim_imagequant INTERFACE IMPORTED)
  target_link_libraries(charanim_imagequant INTERFACE PkgConfig::CHARANIM_LIQ)
endif()
if(NOT TARGET charanim_webp)
  add_library(charanim_webp INTERFACE IMPORTED)
  target_link_libraries(charanim_webp INTERFACE PkgConfig::CHARANIM_WEBP)
endif()
if(NOT TARGET charanim_maxflow)
  add_library(charanim_maxflow INTERFACE IMPORTED)
  target_link_libraries(charanim_maxflow INTERFACE PkgConfig::CHARANIM_MAXFLOW)
endif()
if(NOT TARGET charanim_ffmpeg)
  add_library(charanim_ffmpeg INTERFACE IMPORTED)
  target_link_libraries(charanim_ffmpeg INTERFACE PkgConfig::CHARANIM_FFMPEG)
endif()
# Faces: dlib's HOG face detector and 68-point shape predictor (libdlib-dev, a shared library that
# brings its own BLAS / LAPACK / libpng / libjpeg links; the model file comes from libdlib-data).
find_package(dlib 19.21 REQUIRED CONFIG)
