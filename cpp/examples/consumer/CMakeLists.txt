# Minimal downstream project: uses an *installed* skyreach through its CMake
# package, exactly as a third-party project would.
#
#   cmake --install <skyreach-build> --prefix <prefix>
#   cmake -S cpp/examples/consumer -B build/consumer \
#         -DCMAKE_PREFIX_PATH="<prefix>;<eigen-prefix>"
#   cmake --build build/consumer && ./build/consumer/skyreach_consumer
#
# <eigen-prefix> is only needed when Eigen is not in a default location; with
# the PyPI package cmeel-eigen it is <site-packages>/cmeel.prefix (passing
# <site-packages> works too).
cmake_minimum_required(VERSION 3.18...3.31)
project(skyreach_consumer LANGUAGES CXX)

find_package(skyreach 0.1 CONFIG REQUIRED)
message(STATUS "Using skyreach ${skyreach_VERSION} from ${skyreach_DIR}")

add_executable(skyreach_consumer main.cpp)
target_link_libraries(skyreach_consumer PRIVATE skyreach::core)
# Lets main.cpp cross-check the header against the CMake package version.
target_compile_definitions(skyreach_consumer PRIVATE
  SKYREACH_CONSUMER_PACKAGE_VERSION="${skyreach_VERSION}")
