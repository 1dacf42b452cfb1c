# deltaquad: the C++ flight core, its tests, and (under scikit-build-core) the
# Python extensions deltaquad._core and (the simulated world, with MuJoCo)
# deltaquad._plant.
cmake_minimum_required(VERSION 3.18)
project(deltaquad LANGUAGES CXX VERSION 0.1.0)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(DQ_BUILD_PYTHON "Build the nanobind extension deltaquad._core" ${SKBUILD})
option(DQ_BUILD_TESTS "Build the GoogleTest suites (double and float)" OFF)

# Eigen comes from a package, never vendored: the cmeel-eigen wheel (asked
# through the Python interpreter) or a system install named by CMAKE_PREFIX_PATH.
find_package(Python 3.9 COMPONENTS Interpreter Development.Module)
if(Python_Interpreter_FOUND)
  execute_process(
    COMMAND "${Python_EXECUTABLE}" -m cmeel cmake
    OUTPUT_VARIABLE DQ_CMEEL_PREFIX OUTPUT_STRIP_TRAILING_WHITESPACE
    ERROR_QUIET RESULT_VARIABLE DQ_CMEEL_RC)
  if(DQ_CMEEL_RC EQUAL 0 AND EXISTS "${DQ_CMEEL_PREFIX}")
    list(PREPEND CMAKE_PREFIX_PATH "${DQ_CMEEL_PREFIX}")
  endif()
endif()
find_package(Eigen3 3.4 CONFIG REQUIRED)
message(STATUS "deltaquad: Eigen ${Eigen3_VERSION} from ${Eigen3_DIR}")

add_subdirectory(core)

if(DQ_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests/cpp)
endif()

if(DQ_BUILD_PYTHON)
  add_subdirectory(plant)
  add_subdirectory(bindings)
endif()
