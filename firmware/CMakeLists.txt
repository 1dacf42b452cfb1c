# deltaquad firmware: the flight core built for the STM32F405 (Cortex-M4F) of the
# Crazyflie 2.x. Configure with the toolchain file (docs/firmware.md):
#   cmake -S firmware -B build/firmware -G Ninja \
#         -DCMAKE_TOOLCHAIN_FILE=firmware/cmake/arm-none-eabi.cmake -DDQ_PYTHON=.venv/bin/python
# Outputs:
#   libdq_flight.a  the flight core (core/ in float) + the C interface + the servo bus driver
#   dq_test.elf     the emulated test image (qemu-system-arm -M netduinoplus2)
#   dq_flight.elf   a minimal flight image (init + step), sized by firmware/report
#   dq_pil.elf      the processor-in-the-loop flight image (semihosting or USART1 link, deltaquad.sim.mcu)
#   dq_link_echo.elf  the transports for that link side by side (benchmarks/pil_links.py)
cmake_minimum_required(VERSION 3.18)
project(deltaquad_firmware LANGUAGES C CXX ASM)

if(NOT CMAKE_CROSSCOMPILING)
  message(FATAL_ERROR "firmware/: configure with -DCMAKE_TOOLCHAIN_FILE=firmware/cmake/arm-none-eabi.cmake")
endif()
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_C_STANDARD 11)
# -O3 for both languages (Release): it halves an Eigen step's instructions against -O2.
set(CMAKE_C_FLAGS_RELEASE "-O3")
set(CMAKE_CXX_FLAGS_RELEASE "-O3")

# Eigen (header-only) from the cmeel-eigen wheel of the given Python, as the host build.
set(DQ_PYTHON "python3" CACHE FILEPATH "Python with cmeel-eigen installed")
execute_process(COMMAND "${DQ_PYTHON}" -m cmeel cmake OUTPUT_VARIABLE DQ_CMEEL_PREFIX
                OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET RESULT_VARIABLE DQ_CMEEL_RC)
if(DQ_CMEEL_RC EQUAL 0 AND EXISTS "${DQ_CMEEL_PREFIX}")
  list(PREPEND CMAKE_PREFIX_PATH "${DQ_CMEEL_PREFIX}")
endif()
find_package(Eigen3 3.4 CONFIG REQUIRED)

set(DQ_ROOT ${CMAKE_CURRENT_SOURCE_DIR}/..)
file(GLOB DQ_CORE_SOURCES CONFIGURE_DEPENDS ${DQ_ROOT}/core/src/*.cpp)
# The C interface flies the built-in Delta only: it can give the controller neither an
# external arm model nor the serial arm. ON leaves both out (DQ_DELTA_ONLY: no
# FlightController::set_arm_model / set_ee_serial, no serial_arm.cpp, no
# serial_ee_hold_update; ctf_update_into refuses an external model with invalid_input).
option(DQ_FW_DELTA_ONLY "Firmware: the built-in Delta arm only (no serial arm, no external arm model)" ON)
if(DQ_FW_DELTA_ONLY)
  list(FILTER DQ_CORE_SOURCES EXCLUDE REGEX "/serial_arm\\.cpp$")
endif()
# Parts the C interface can switch on, which a build may leave out for flash (ON keeps
# them): the payload estimators (enable_payload_estimate) and the centre-of-mass hold
# (enable_com_hold). Left out, dq_fc_init refuses the switch with
# DQ_ERR_PAYLOAD_ESTIMATE_LEFT_OUT / DQ_ERR_COM_HOLD_LEFT_OUT.
option(DQ_FW_PAYLOAD_ESTIMATE "Firmware: the payload estimators (enable_payload_estimate)" ON)
option(DQ_FW_COM_HOLD "Firmware: the centre-of-mass hold (enable_com_hold)" ON)

# One set of definitions for every target here: structs that cross objects
# must agree on Eigen's alignment (EIGEN_MAX_STATIC_ALIGN_BYTES).
add_library(dq_defs INTERFACE)
target_compile_definitions(dq_defs INTERFACE
  DQ_REAL_FLOAT           # dq::real = float
  DQ_NO_DOUBLE            # no double-precision code (the L1 design comes from the ground)
  NDEBUG EIGEN_NO_DEBUG   # no asserts (they pull in stdio)
  EIGEN_NO_MALLOC         # Eigen never allocates (fixed sizes only)
  EIGEN_MPL2_ONLY
  EIGEN_MAX_STATIC_ALIGN_BYTES=0
  EIGEN_DONT_VECTORIZE
  $<$<BOOL:${DQ_FW_DELTA_ONLY}>:DQ_DELTA_ONLY>
  $<$<NOT:$<BOOL:${DQ_FW_PAYLOAD_ESTIMATE}>>:DQ_NO_PAYLOAD_ESTIMATE>
  $<$<NOT:$<BOOL:${DQ_FW_COM_HOLD}>>:DQ_NO_COM_HOLD>)
target_compile_options(dq_defs INTERFACE -Wall -Wextra -Wdouble-promotion -Werror=double-promotion -ffp-contract=off)

add_library(dq_flight STATIC ${DQ_CORE_SOURCES} src/dq_flight.cpp src/dq_servo_bus.c src/dq_link.c)
# Sources no step of the Delta's flight runs (status names, the airframe's checks, health
# monitoring, the serial arm when it is built): optimised for size. The step's
# own init-time functions are marked DQ_COLD (core/include/dq/types.hpp), likewise -Os.
set_source_files_properties(${DQ_ROOT}/core/src/types.cpp ${DQ_ROOT}/core/src/quadrotor.cpp
                            ${DQ_ROOT}/core/src/health.cpp ${DQ_ROOT}/core/src/serial_arm.cpp
                            PROPERTIES COMPILE_OPTIONS "-Os")
target_include_directories(dq_flight PUBLIC include PRIVATE ${DQ_ROOT}/core/include)
target_link_libraries(dq_flight PRIVATE Eigen3::Eigen PUBLIC dq_defs)

# Startup (vectors, FPU enable, .data/.bss, constructors) and the linker script:
# no heap (no _sbrk) and no stdio system calls (no _write, _read, ...), so a
# malloc, new or printf anywhere fails to link.
add_library(dq_startup OBJECT startup/startup.c startup/semihosting.c)
target_include_directories(dq_startup PUBLIC startup)
target_link_libraries(dq_startup PUBLIC dq_defs)
set(DQ_LD ${CMAKE_CURRENT_SOURCE_DIR}/startup/stm32f405.ld)

function(dq_image name)
  add_executable(${name} ${ARGN} $<TARGET_OBJECTS:dq_startup>)
  target_include_directories(${name} PRIVATE startup)
  target_link_libraries(${name} PRIVATE dq_flight dq_defs m)
  set_target_properties(${name} PROPERTIES SUFFIX ".elf" LINKER_LANGUAGE C LINK_DEPENDS ${DQ_LD})
  target_link_options(${name} PRIVATE -T${DQ_LD} -Wl,-Map=$<TARGET_FILE_DIR:${name}>/${name}.map
                      -Wl,--print-memory-usage)
endfunction()

dq_image(dq_test test/test_main.cpp)
dq_image(dq_flight_image test/flight_main.c)
set_target_properties(dq_flight_image PROPERTIES OUTPUT_NAME dq_flight)
dq_image(dq_pil pil/pil_main.c)
dq_image(dq_link_echo pil/link_echo.c)
# the test image calls the core's kinematics and dynamics directly too
target_include_directories(dq_test PRIVATE ${DQ_ROOT}/core/include)
target_link_libraries(dq_test PRIVATE Eigen3::Eigen)
