# nanobind extension deltaquad._plant: the simulated world (plant/), linked to
# libmujoco from the mujoco wheel; found at run time next door in site-packages
# (rpath $ORIGIN/../mujoco). deltaquad._core stays free of MuJoCo.
file(GLOB DQ_PLANT_BIND_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
nanobind_add_module(_plant NB_STATIC ${DQ_PLANT_BIND_SOURCES})
target_link_libraries(_plant PRIVATE dq_plant)
target_compile_options(_plant PRIVATE -Wall -Wextra)
set_target_properties(_plant PROPERTIES BUILD_RPATH "${DQ_MUJOCO_DIR}" INSTALL_RPATH "$ORIGIN/../mujoco")
install(TARGETS _plant LIBRARY DESTINATION deltaquad)
nanobind_add_stub(_plant_stub MODULE _plant OUTPUT _plant.pyi
                  PYTHON_PATH $<TARGET_FILE_DIR:_plant> DEPENDS _plant)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/_plant.pyi DESTINATION deltaquad)
