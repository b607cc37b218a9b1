/* Output of the gtest_lite runner (tests/support/gtest_lite) on the target: the debug console. */
#include "firmware/platform/cortex_m/semihosting.h"

void cfn_gtest_lite_write(const char* text) { cfn_semihosting_write0(text); }
