# CMake toolchain for Debian's gcc-arm-none-eabi (with libnewlib-arm-none-eabi and
# libstdc++-arm-none-eabi-newlib): the STM32F405 of the Crazyflie 2.x, a Cortex-M4F
# with the single-precision FPU, hard-float ABI.
set(CMAKE_SYSTEM_NAME Generic)
set(CMAKE_SYSTEM_PROCESSOR arm)
set(CMAKE_C_COMPILER arm-none-eabi-gcc)
set(CMAKE_CXX_COMPILER arm-none-eabi-g++)
set(CMAKE_ASM_COMPILER arm-none-eabi-gcc)
set(CMAKE_OBJCOPY arm-none-eabi-objcopy CACHE FILEPATH "")
set(CMAKE_SIZE arm-none-eabi-size CACHE FILEPATH "")
# Compiler checks build a static library: no link step before our startup code exists.
set(CMAKE_TRY_COMPILE_TARGET_TYPE STATIC_LIBRARY)

set(DQ_MCU_FLAGS "-mcpu=cortex-m4 -mthumb -mfpu=fpv4-sp-d16 -mfloat-abi=hard")
# -fno-math-errno: sqrtf becomes the VSQRT instruction (else a libm call that sets errno).
# -fsingle-precision-constant is not used: double literals are kept out of the
# sources and -Wdouble-promotion reports any promotion.
set(DQ_COMMON_FLAGS "${DQ_MCU_FLAGS} -ffunction-sections -fdata-sections -fno-math-errno -Wdouble-promotion")
set(CMAKE_C_FLAGS_INIT "${DQ_COMMON_FLAGS}")
set(CMAKE_CXX_FLAGS_INIT "${DQ_COMMON_FLAGS} -fno-exceptions -fno-rtti -fno-threadsafe-statics -fno-use-cxa-atexit")
set(CMAKE_ASM_FLAGS_INIT "${DQ_MCU_FLAGS}")
set(CMAKE_EXE_LINKER_FLAGS_INIT "${DQ_MCU_FLAGS} -nostartfiles -Wl,--gc-sections")

# Programs from the host, libraries and headers for the target; packages (Eigen's
# CMake config, header-only) may come from the host.
set(CMAKE_FIND_ROOT_PATH_MODE_PROGRAM NEVER)
set(CMAKE_FIND_ROOT_PATH_MODE_LIBRARY ONLY)
set(CMAKE_FIND_ROOT_PATH_MODE_INCLUDE ONLY)
set(CMAKE_FIND_ROOT_PATH_MODE_PACKAGE BOTH)
