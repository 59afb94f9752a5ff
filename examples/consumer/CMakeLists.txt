# A program outside cedar's tree that uses an installed cedar (issue 10 part 3):
#
#   cmake --install build/release --prefix /opt/cedar
#   cmake -S examples/consumer -B /tmp/consumer -DCMAKE_PREFIX_PATH=/opt/cedar
#   cmake --build /tmp/consumer && /tmp/consumer/consumer examples/bracket.json bracket.stl
#
# The test suite does exactly this in a temporary prefix (ctest -L consumer).
cmake_minimum_required(VERSION 3.25)
project(cedar_consumer LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)

find_package(cedar 0.1 REQUIRED)

add_executable(consumer main.cpp)
target_link_libraries(consumer PRIVATE cedar::cedar)
