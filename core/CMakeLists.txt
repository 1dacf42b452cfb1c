# The flight core, built twice from the same sources: dq_core (dq::real =
# double, the host) and dq_core_f (dq::real = float, the microcontroller's
# type). Each precision lives in its own inline namespace (dq::f64, dq::f32).
file(GLOB DQ_CORE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)

function(dq_add_core name)
  add_library(${name} STATIC ${DQ_CORE_SOURCES})
  target_include_directories(${name} PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
  target_link_libraries(${name} PUBLIC Eigen3::Eigen)
  # Flight code: no exceptions, no RTTI, no heap (Eigen fixed-size only).
  target_compile_options(${name} PRIVATE -fno-exceptions -fno-rtti -Wall -Wextra -Wpedantic
                                         -Wshadow -Wconversion -Wno-sign-conversion)
  target_compile_definitions(${name} PRIVATE EIGEN_NO_MALLOC)
  target_compile_definitions(${name} PUBLIC EIGEN_MPL2_ONLY)
endfunction()

dq_add_core(dq_core)
dq_add_core(dq_core_f)
target_compile_definitions(dq_core_f PUBLIC DQ_REAL_FLOAT)
