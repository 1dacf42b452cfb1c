# nanobind extension deltaquad._core: one bind_<header>.cpp per core header,
# one module entry point (module.cpp), generated .pyi stubs.
find_package(nanobind CONFIG REQUIRED)
file(GLOB DQ_BIND_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
nanobind_add_module(_core NB_STATIC ${DQ_BIND_SOURCES})
target_link_libraries(_core PRIVATE dq_core)
target_compile_options(_core PRIVATE -Wall -Wextra)
install(TARGETS _core LIBRARY DESTINATION deltaquad)
nanobind_add_stub(_core_stub MODULE _core OUTPUT _core.pyi
                  PYTHON_PATH $<TARGET_FILE_DIR:_core> DEPENDS _core
                  MARKER_FILE py.typed)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/_core.pyi ${CMAKE_CURRENT_BINARY_DIR}/py.typed
        DESTINATION deltaquad)

add_subdirectory(plant)
