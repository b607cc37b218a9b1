// An image that faults on purpose: the HardFault handler must name the fault and end QEMU
// with exit status 3 at once (not hang until the CTest timeout). Status 3 reaching CTest also
// shows SYS_EXIT_EXTENDED carries the exit code (plain SYS_EXIT can only say 0 or 1).
#include <gtest/gtest.h>

TEST(Fault, UndefinedInstructionEndsTheImage) {
  __builtin_trap();  // `udf`: a UsageFault, escalated to HardFault (UsageFault not enabled)
}
