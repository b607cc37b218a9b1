# Cross toolchain for the flight controller target: Arm Cortex-M7, GNU Arm Embedded (arm-none-eabi).
#
# The soft-float ABI is deliberate even though the M7 has an FPU: the core is integer/fixed-point
# only, and with -mfloat-abi=soft any float or double that slips into it becomes a call to an
# __aeabi_f* / __aeabi_d* helper, which the link check (tests/toolchain/link_check.sh) rejects.
set(CMAKE_SYSTEM_NAME Generic)
set(CMAKE_SYSTEM_PROCESSOR arm)

set(CMAKE_C_COMPILER arm-none-eabi-gcc)
set(CMAKE_CXX_COMPILER arm-none-eabi-g++)
set(CMAKE_ASM_COMPILER arm-none-eabi-gcc)
find_program(CMAKE_AR arm-none-eabi-ar REQUIRED)
find_program(CMAKE_RANLIB arm-none-eabi-ranlib REQUIRED)
find_program(CMAKE_NM arm-none-eabi-nm REQUIRED)
find_program(CMAKE_OBJDUMP arm-none-eabi-objdump REQUIRED)
find_program(CMAKE_OBJCOPY arm-none-eabi-objcopy REQUIRED)
find_program(CFN_ARM_SIZE arm-none-eabi-size REQUIRED)

# Without a linker script and startup code an executable cannot link, so CMake's compiler
# checks build a static library instead.
set(CMAKE_TRY_COMPILE_TARGET_TYPE STATIC_LIBRARY)

set(CFN_CORTEX_M7_ARCH_FLAGS "-mcpu=cortex-m7 -mthumb -mfloat-abi=soft")
set(CMAKE_C_FLAGS_INIT "${CFN_CORTEX_M7_ARCH_FLAGS} -ffunction-sections -fdata-sections")
set(CMAKE_CXX_FLAGS_INIT
    "${CFN_CORTEX_M7_ARCH_FLAGS} -ffunction-sections -fdata-sections -fno-exceptions -fno-rtti -fno-threadsafe-statics")
set(CMAKE_ASM_FLAGS_INIT "${CFN_CORTEX_M7_ARCH_FLAGS}")
# newlib-nano for the test images; the startup code is our own (toolchain/CortexM7Test.cmake).
set(CMAKE_EXE_LINKER_FLAGS_INIT "--specs=nano.specs -nostartfiles -Wl,--gc-sections")

# Find headers and libraries of the target only, programs of the build machine.
set(CMAKE_FIND_ROOT_PATH_MODE_PROGRAM NEVER)
set(CMAKE_FIND_ROOT_PATH_MODE_LIBRARY ONLY)
set(CMAKE_FIND_ROOT_PATH_MODE_INCLUDE ONLY)
set(CMAKE_FIND_ROOT_PATH_MODE_PACKAGE ONLY)
