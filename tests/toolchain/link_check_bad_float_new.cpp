// Deliberately bad "core" object for the link check's self-test: a float multiply (an
// __aeabi_fmul call under the soft-float ABI) and an allocating new (_Znwj). Never linked.
#include <new>

float link_check_bad_scale(float value, float gain) { return value * gain; }

int* link_check_bad_allocate() { return new int(42); }
