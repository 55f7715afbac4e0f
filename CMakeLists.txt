cmake_minimum_required(VERSION 3.18)
project(ledvae VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
# Position-independent code everywhere: the Python module (python/) links the static libraries into a shared object.
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(LEDVAE_BUILD_TESTS "Build the GoogleTest suites" ON)
# scripts/fuzz.sh: with clang, only the analysis libraries (instrumented) and the libFuzzer targets of tests/fuzz.
option(LEDVAE_FUZZERS "Build the libFuzzer targets (clang) instead of the application" OFF)
# The sanitized CI subset (scripts/sanitize.sh --subset, run by .ci/run): the analysis libraries and their
# tests (readers, geometry and registration, genetics, statistics, the fuzz corpus), without LibTorch.
option(LEDVAE_ANALYSIS_ONLY "Build only the analysis libraries and their tests" OFF)
if(LEDVAE_FUZZERS)
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-omit-frame-pointer -g)
  add_link_options(-fsanitize=address,undefined)
endif()

# Order matters on Debian 12: Eigen's config before VTK's, and C enabled above.
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(Threads REQUIRED)
find_package(Boost 1.74 REQUIRED COMPONENTS program_options)
find_package(nlohmann_json 3.10 REQUIRED)
find_package(VTK 9 REQUIRED COMPONENTS
  CommonCore CommonDataModel IOLegacy IOXML IOImage
  RenderingCore RenderingOpenGL2 RenderingAnnotation RenderingFreeType InteractionStyle InteractionWidgets
  ChartsCore ViewsContext2D RenderingContext2D RenderingContextOpenGL2)
if(NOT LEDVAE_FUZZERS AND NOT LEDVAE_ANALYSIS_ONLY)
  # -DCMAKE_PREFIX_PATH=/path/to/libtorch picks another LibTorch, e.g. a CUDA build (README, "On a GPU").
  find_package(Torch REQUIRED)
  if(TORCH_CUDA_LIBRARIES)
    message(STATUS "ledvae: LibTorch ${Torch_VERSION} with CUDA (${TORCH_INSTALL_PREFIX}): --device cuda trains, encodes and generates on a GPU")
  else()
    message(STATUS "ledvae: LibTorch ${Torch_VERSION} is CPU-only (${TORCH_INSTALL_PREFIX}): --device cuda will be refused with exit 2")
  endif()
endif()
find_package(CGAL REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(Nettle REQUIRED IMPORTED_TARGET nettle)
find_path(SPECTRA_INCLUDE_DIR Spectra/SymEigsShiftSolver.h REQUIRED)

add_compile_options(-Wall -Wextra)

set(LEDVAE_SHARED_DIR "${CMAKE_SOURCE_DIR}/../shared" CACHE PATH "Folder with the shared test data (templates)")

add_subdirectory(analysis)
if(LEDVAE_FUZZERS)
  add_subdirectory(tests/fuzz)
  return()
endif()
if(LEDVAE_ANALYSIS_ONLY)
  enable_testing()
  add_subdirectory(tests)
  return()
endif()
add_subdirectory(encoder)
add_subdirectory(viz)
add_subdirectory(workflows)
add_subdirectory(studies)
add_subdirectory(cli)
add_subdirectory(python)
if(LEDVAE_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
