# nanobind extension deltaquad._core: one bind_<header>.cpp per core header,
# one module entry point (module.cpp), generated .pyi stubs.
find_package(nanobind CONFIG REQUIRED)
file(GLOB DQ_BIND_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
nanobind_add_module(_core NB_STATIC ${DQ_BIND_SOURCES})
target_link_libraries(_core PRIVATE dq_core)
# The firmware's host-portable parts: the servo bus driver (C), the flight
# controller's C interface, here over the double-precision core, and the
# processor-in-the-loop link's reply layout (dq_link.c).
enable_language(C)
target_sources(_core PRIVATE ${PROJECT_SOURCE_DIR}/firmware/src/dq_servo_bus.c
                             ${PROJECT_SOURCE_DIR}/firmware/src/dq_flight.cpp
                             ${PROJECT_SOURCE_DIR}/firmware/src/dq_link.c)
target_include_directories(_core PRIVATE ${PROJECT_SOURCE_DIR}/firmware/include)
target_compile_options(_core PRIVATE -Wall -Wextra)
# The same C interface over the float core (dq::real = float, the chip's type) for the
# host-float reference of processor-in-the-loop runs: its C symbols renamed dq_f32_*
# (the core's C++ symbols differ by their inline namespace, dq::f32).
add_library(dq_flight_f32 STATIC ${PROJECT_SOURCE_DIR}/firmware/src/dq_flight.cpp)
target_include_directories(dq_flight_f32 PRIVATE ${PROJECT_SOURCE_DIR}/firmware/include)
target_link_libraries(dq_flight_f32 PRIVATE dq_core_f)
target_compile_definitions(dq_flight_f32 PRIVATE dq_fc_init=dq_f32_fc_init dq_fc_step=dq_f32_fc_step dq_fc_step_arm=dq_f32_fc_step_arm
  dq_fc_telemetry=dq_f32_fc_telemetry dq_fc_error_name=dq_f32_fc_error_name
  dq_fc_reference_params=dq_f32_fc_reference_params)
target_link_libraries(_core PRIVATE dq_flight_f32)  # dq_core_f follows as link-only (no DQ_REAL_FLOAT here)

# SLEEF (Debian's libsleef-dev): vectorised atan/sincos for the batch loops,
# chosen at run time by CPU (simd_math.cpp). Without it the loops use std::.
find_path(SLEEF_INCLUDE_DIR sleef.h PATH_SUFFIXES x86_64-linux-gnu)
find_library(SLEEF_LIBRARY sleef)
if(SLEEF_INCLUDE_DIR AND SLEEF_LIBRARY AND CMAKE_SYSTEM_PROCESSOR MATCHES "x86_64|AMD64")
  message(STATUS "deltaquad: SLEEF ${SLEEF_LIBRARY} (vectorised batch kernels)")
  target_include_directories(_core PRIVATE ${SLEEF_INCLUDE_DIR})
  target_link_libraries(_core PRIVATE ${SLEEF_LIBRARY})
  target_compile_definitions(_core PRIVATE DQ_HAVE_SLEEF)
  set_source_files_properties(simd_math_avx512.cpp PROPERTIES COMPILE_OPTIONS "-mavx512f;-O3")
  set_source_files_properties(simd_math_avx2.cpp PROPERTIES COMPILE_OPTIONS "-mavx2;-mfma;-O3")
else()
  message(WARNING "deltaquad: SLEEF not found (apt install libsleef-dev); batch kernels fall back to std::")
endif()
install(TARGETS _core LIBRARY DESTINATION deltaquad)
nanobind_add_stub(_core_stub MODULE _core OUTPUT _core.pyi
                  PYTHON_PATH $<TARGET_FILE_DIR:_core> DEPENDS _core
                  MARKER_FILE py.typed)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/_core.pyi ${CMAKE_CURRENT_BINARY_DIR}/py.typed
        DESTINATION deltaquad)

add_subdirectory(plant)
