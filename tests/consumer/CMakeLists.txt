# A minimal downstream project: finds the installed nasrl and trains nothing, just uses the API.
cmake_minimum_required(VERSION 3.25)
project(nasrl_consumer LANGUAGES CXX)
find_package(nasrl 0.2 CONFIG REQUIRED)
add_executable(nasrl_consumer main.cpp)
target_link_libraries(nasrl_consumer PRIVATE nasrl::nasrl)
target_compile_options(nasrl_consumer PRIVATE -Wall -Wextra -Wpedantic -Werror)
