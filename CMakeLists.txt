cmake_minimum_required(VERSION 3.18)
project(refold VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
# position-independent code, so the Python module (a shared object) can link the libraries
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()
# -march=x86-64-v3: AVX2/FMA, present on every machine we target; override with REFOLD_MARCH.
set(REFOLD_MARCH "x86-64-v3" CACHE STRING "value for -march")
set(CMAKE_CXX_FLAGS_RELEASE "-O2 -DNDEBUG")
add_compile_options(-Wall -Wextra -Wno-unused-parameter -march=${REFOLD_MARCH})

# libFuzzer harnesses (fuzz/, scripts/fuzz.sh): clang only; every target is then built with
# ASan and UBSan and instrumented for coverage. Off in the normal build and in CI.
option(REFOLD_FUZZ "build the fuzz/ harnesses (clang)" OFF)
if(REFOLD_FUZZ)
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-omit-frame-pointer -g)
  add_link_options(-fsanitize=address,undefined)
endif()

find_program(CCACHE_PROGRAM ccache)
if(CCACHE_PROGRAM)
  set(CMAKE_CXX_COMPILER_LAUNCHER ${CCACHE_PROGRAM})
endif()



find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(nlohmann_json 3 REQUIRED)
find_package(CLI11 REQUIRED)
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs)
find_package(HDF5 REQUIRED COMPONENTS C)
find_package(Threads REQUIRED)
find_package(GTest REQUIRED)
find_package(benchmark QUIET)
# Python bindings (python/, docs/python.md): Debian's interpreter, whose python3-numpy the tests
# import, rather than whatever `python3` comes first on the PATH
if(NOT Python_EXECUTABLE AND EXISTS /usr/bin/python3)
  set(Python_EXECUTABLE /usr/bin/python3)
endif()
set(PYBIND11_FINDPYTHON ON)
find_package(pybind11 CONFIG QUIET)

enable_testing()
include(GoogleTest)

# refold_add_test(NAME SOURCES... LIBS ...): one gtest binary, registered with CTest.
function(refold_add_test name)
  cmake_parse_arguments(T "" "" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${T_SOURCES})
  target_link_libraries(${name} PRIVATE ${T_LIBS} GTest::gtest GTest::gtest_main)
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60
    PROPERTIES ENVIRONMENT "REFOLD_SOURCE_DIR=${PROJECT_SOURCE_DIR}")
endfunction()

add_compile_definitions(REFOLD_VERSION="${PROJECT_VERSION}")

# modules, in dependency order (see docs/architecture.md)
add_subdirectory(src/core)
add_subdirectory(src/render)
add_subdirectory(src/manip)
add_subdirectory(src/sim)
add_subdirectory(src/data)
add_subdirectory(src/perception)
add_subdirectory(src/nn)
add_subdirectory(src/estimate)
add_subdirectory(src/predict)
add_subdirectory(src/correct)
add_subdirectory(src/eval)
add_subdirectory(src/cli)
if(benchmark_FOUND)
  add_subdirectory(bench)
endif()
if(pybind11_FOUND)
  add_subdirectory(python)
else()
  message(STATUS "pybind11 not found: the Python module is not built (scripts/setup.sh installs it)")
endif()
if(REFOLD_FUZZ)
  add_subdirectory(fuzz)
endif()
