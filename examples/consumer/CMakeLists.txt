# A program outside srmpc's build that uses the installed libraries (docs/install.md):
#   cmake --install build --prefix /tmp/srmpc-prefix
#   cmake -S examples/consumer -B /tmp/consumer -DCMAKE_PREFIX_PATH=/tmp/srmpc-prefix
#   cmake --build /tmp/consumer && /tmp/consumer/srmpc_consumer
# tests/install/install_consumer_test.cmake does exactly this (ctest -R install_consumer).
cmake_minimum_required(VERSION 3.24)
project(srmpc_consumer LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)

find_package(srmpc CONFIG REQUIRED)
message(STATUS "srmpc ${srmpc_VERSION} from ${srmpc_DIR}")

add_executable(srmpc_consumer main.cpp)
target_compile_options(srmpc_consumer PRIVATE -Wall -Wextra -Wpedantic)
target_link_libraries(srmpc_consumer PRIVATE srmpc::sr_engine srmpc::qp)
