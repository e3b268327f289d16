cmake_minimum_required(VERSION 3.25)
project(navrl VERSION 0.1.0 LANGUAGES C CXX)

# navrl: a distributed actor/learner system (Fast DDS) that trains depth-camera navigation
# policies for quadrotors. See README.md and DESIGN.md.

option(NAVRL_BUILD_TESTS "Build the GoogleTest suite and benchmarks" ON)

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)

find_program(NAVRL_CCACHE ccache)
if(NAVRL_CCACHE)
  set(CMAKE_CXX_COMPILER_LAUNCHER ${NAVRL_CCACHE})
  set(CMAKE_C_COMPILER_LAUNCHER ${NAVRL_CCACHE})
endif()

list(APPEND CMAKE_MODULE_PATH ${CMAKE_CURRENT_SOURCE_DIR}/cmake)
include(NavrlDependencies)

# Warnings for navrl's own code (generated IDL code gets fewer, see idl/CMakeLists.txt).
add_library(navrl_warnings INTERFACE)
target_compile_options(navrl_warnings INTERFACE -Wall -Wextra -Wpedantic -Wshadow
                                                -Wnon-virtual-dtor -Wno-unused-parameter)

# Where the installed tree or the source tree keeps deploy/ (profiles, presets, layouts).
set(NAVRL_DEPLOY_DIR ${CMAKE_CURRENT_SOURCE_DIR}/deploy)

add_subdirectory(idl)
add_subdirectory(common)
add_subdirectory(actors)
add_subdirectory(learner)
add_subdirectory(deploy)

# The navrl executable: git-style subcommands, each registered by the library of the folder
# that owns it. Its main sits here, above common/, actors/ and learner/, so that common/
# depends on neither (actors/ and learner/ use common/, never the reverse).
add_executable(navrl navrl_main.cpp)
target_link_libraries(navrl PRIVATE navrl_common navrl_actors navrl_learner navrl_warnings)
set_target_properties(navrl PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
install(TARGETS navrl RUNTIME DESTINATION bin)

if(NAVRL_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
