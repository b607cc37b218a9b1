// Deliberately bad object for the link check's self-test: compiled with the hard-float ABI and
// the M7's FPU (see CMakeLists.txt), so it holds FPU instructions. Never linked.
float link_check_bad_fpu_scale(float value, float gain) { return value * gain; }
