# The simulated world (not flight code): environment models (header-only,
# plant/include/dqp) and the MuJoCo stepping loop (dq_plant). Double precision,
# may allocate at setup, never per step. libmujoco and its headers come from the
# mujoco wheel (mujoco-core), located through the build Python.
execute_process(
  COMMAND "${Python_EXECUTABLE}" -c
          "import importlib.util, os; s = importlib.util.find_spec('mujoco'); print(os.path.dirname(s.origin) if s else '')"
  OUTPUT_VARIABLE DQ_MUJOCO_DIR OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET)
file(GLOB DQ_MUJOCO_LIB "${DQ_MUJOCO_DIR}/libmujoco.so.*")
if(NOT DQ_MUJOCO_LIB OR NOT EXISTS "${DQ_MUJOCO_DIR}/include/mujoco/mujoco.h")
  message(FATAL_ERROR "deltaquad: the mujoco wheel (libmujoco.so.* and include/mujoco) was not found through "
                      "${Python_EXECUTABLE}; install the mujoco pinned in pyproject.toml ([build-system] requires) into the build environment")
endif()
list(GET DQ_MUJOCO_LIB 0 DQ_MUJOCO_LIB)
message(STATUS "deltaquad: MuJoCo ${DQ_MUJOCO_LIB}")
add_library(dq_mujoco SHARED IMPORTED GLOBAL)
set_target_properties(dq_mujoco PROPERTIES IMPORTED_LOCATION "${DQ_MUJOCO_LIB}"
                      INTERFACE_INCLUDE_DIRECTORIES "${DQ_MUJOCO_DIR}/include")
set(DQ_MUJOCO_DIR "${DQ_MUJOCO_DIR}" CACHE INTERNAL "")

file(GLOB DQ_PLANT_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(dq_plant STATIC ${DQ_PLANT_SOURCES})
# firmware/include: dq_servo_bus.h's RX-24F figures (servo.hpp)
target_include_directories(dq_plant PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include ${PROJECT_SOURCE_DIR}/firmware/include)
# The FlightController port (flight_controller_port.hpp) links the double core.
target_link_libraries(dq_plant PUBLIC dq_mujoco dq_core)
target_compile_options(dq_plant PRIVATE -Wall -Wextra -Wshadow)
