# A tiny project that uses the installed charanim package (built by tests/consumer/run.sh).
cmake_minimum_required(VERSION 3.25)
project(charanim_consumer LANGUAGES CXX)
find_package(charanim REQUIRED)
add_executable(consumer main.cpp)
target_link_libraries(consumer PRIVATE charanim::charanim)
