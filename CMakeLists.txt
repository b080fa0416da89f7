cmake_minimum_required(VERSION 3.20)
# C is enabled because CMake's FindHDF5 needs it.
project(amrcast VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE RelWithDebInfo CACHE STRING "Build type" FORCE)
endif()

option(AMRCAST_WERROR "Treat compiler warnings as errors" OFF)
option(AMRCAST_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(AMRCAST_BUILD_BENCH "Build the Google Benchmark programs in bench/" ON)
option(AMRCAST_FUZZ "Build the libFuzzer targets (clang)" OFF)

find_program(CCACHE_PROGRAM ccache)
if(CCACHE_PROGRAM)
  set(CMAKE_C_COMPILER_LAUNCHER "${CCACHE_PROGRAM}")
  set(CMAKE_CXX_COMPILER_LAUNCHER "${CCACHE_PROGRAM}")
endif()

# Warnings and sanitizers are interface targets that every amrcast target links.
add_library(amrcast_warnings INTERFACE)
target_compile_options(amrcast_warnings INTERFACE -Wall -Wextra -Wpedantic -Wshadow
  -Wnon-virtual-dtor -Wcast-align -Woverloaded-virtual
  $<$<BOOL:${AMRCAST_WERROR}>:-Werror>)
add_library(amrcast::warnings ALIAS amrcast_warnings)

add_library(amrcast_sanitizers INTERFACE)
if(AMRCAST_SANITIZE)
  target_compile_options(amrcast_sanitizers INTERFACE -fsanitize=address,undefined
    -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  target_link_options(amrcast_sanitizers INTERFACE -fsanitize=address,undefined)
endif()
add_library(amrcast::sanitizers ALIAS amrcast_sanitizers)
if(AMRCAST_FUZZ)
  # Coverage feedback for libFuzzer in every library the targets reach.
  add_compile_options(-fsanitize=fuzzer-no-link)
endif()

# Shared libraries (FindOpenVDB also sets this): the renderer loads amrcast_dataset_vdb, and
# with it OpenVDB, only when it reads float data.
set(BUILD_SHARED_LIBS ON)
find_package(HDF5 REQUIRED COMPONENTS C)
find_package(CLI11 CONFIG REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(TBB CONFIG REQUIRED)
find_package(ZLIB REQUIRED)
list(APPEND CMAKE_MODULE_PATH /usr/lib/x86_64-linux-gnu/cmake/OpenVDB)
find_package(OpenVDB REQUIRED)
find_package(OpenEXR CONFIG REQUIRED)
find_package(PNG REQUIRED)
find_package(Freetype REQUIRED)
find_package(muparser CONFIG REQUIRED)
find_package(MPI REQUIRED COMPONENTS CXX)

# amrcast_library(NAME [SHARED] SOURCES … [PUBLIC …] [PRIVATE …]): the library of one folder,
# amrcast::NAME, with the warnings, the sanitizers and the source root on its include path.
function(amrcast_library name)
  cmake_parse_arguments(L "SHARED" "" "SOURCES;PUBLIC;PRIVATE" ${ARGN})
  set(kind)
  if(L_SHARED)
    set(kind SHARED)
  endif()
  add_library(amrcast_${name} ${kind} ${L_SOURCES})
  add_library(amrcast::${name} ALIAS amrcast_${name})
  target_include_directories(amrcast_${name} PUBLIC ${PROJECT_SOURCE_DIR})
  target_link_libraries(amrcast_${name} PUBLIC ${L_PUBLIC} amrcast::sanitizers
    PRIVATE ${L_PRIVATE} amrcast::warnings)
endfunction()

# The libraries, in dependency order (docs/architecture.md): each links only those above it.
add_subdirectory(common)
add_subdirectory(flash)
add_subdirectory(dataset)
add_subdirectory(convert)
add_subdirectory(render)
add_subdirectory(report)
add_subdirectory(synth)
add_subdirectory(cli)

include(CTest)
add_subdirectory(examples)
if(BUILD_TESTING)
  find_package(GTest REQUIRED)
  add_subdirectory(tests)
endif()
if(AMRCAST_BUILD_BENCH)
  find_package(benchmark REQUIRED)
  add_subdirectory(bench)
endif()
