// fc_image: the smallest complete firmware image of the core for the Cortex-M7. The link check
// (tests/toolchain) reports its flash and RAM; CTest boots it under QEMU (fc_image_boots).
//
// With the FlightController present, main() flies 2 s of simulated 500 Hz steps (armed, PID1 on
// fresh level inputs and waypoints straight ahead) and exits 0 when every step ran and the
// motors spin; otherwise the image only proves that startup and the core link and boot.
#include <cstddef>
#include <cstdint>

#include "firmware/platform/cortex_m/semihosting.h"

#if __has_include("firmware/core/fc/flight_controller.hpp")
#include "firmware/core/fc/flight_controller.hpp"
#define CFN_FC_IMAGE_HAS_FLIGHT_CONTROLLER 1
#else
#define CFN_FC_IMAGE_HAS_FLIGHT_CONTROLLER 0
#endif

extern "C" std::uint32_t __stack_limit;  // toolchain/mps2-an500.ld
extern "C" std::uint32_t __stack_top;

// Firmware never returns from main into a C library exit, so destructors of statics are never
// registered: this keeps newlib's atexit machinery (and its malloc) out of the image.
extern "C" int __aeabi_atexit(void*, void (*)(void*), void*);  // the ABI's, declared for -Wmissing-declarations
int main();
extern "C" int __aeabi_atexit(void*, void (*)(void*), void*) { return 0; }

namespace {

constexpr std::uint32_t kStackPaint = 0xC0FFEE11u;

// Paints the unused stack below the caller's frame so that peak_stack_bytes() can find the
// deepest word written since (stack painting: the usual high-water mark on bare metal).
__attribute__((noinline)) void paint_stack() {
  std::uint32_t* sp = nullptr;
  __asm__ volatile("mov %0, sp" : "=r"(sp));
  for (std::uint32_t* word = &__stack_limit; word < sp - 16; ++word) {
    *word = kStackPaint;
  }
}

std::uint32_t peak_stack_bytes() {
  const std::uint32_t* word = &__stack_limit;
  while (word < &__stack_top && *word == kStackPaint) {
    ++word;
  }
  return static_cast<std::uint32_t>(reinterpret_cast<std::uintptr_t>(&__stack_top) -
                                    reinterpret_cast<std::uintptr_t>(word));
}

// Writes "<label><value>\n" to the debug console.
void write_number_line(const char* label, std::uint32_t value) {
  char text[96];
  std::size_t n = 0;
  while (label[n] != '\0' && n < 80) {
    text[n] = label[n];
    ++n;
  }
  char digits[10];
  std::size_t count = 0;
  do {
    digits[count++] = static_cast<char>('0' + value % 10u);
    value /= 10u;
  } while (value != 0u);
  while (count > 0) {
    text[n++] = digits[--count];
  }
  text[n++] = '\n';
  text[n] = '\0';
  cfn_semihosting_write0(text);
}

// Written so that the optimiser must keep the whole computation of the motor commands.
volatile std::int32_t g_motor_sink = 0;

#if CFN_FC_IMAGE_HAS_FLIGHT_CONTROLLER
constexpr std::uint32_t kSteps = 1000;      // 2 s at 500 Hz
constexpr std::uint32_t kStepUs = 2000;

int fly() {
  namespace fc = cfn::fc;
  // Static, as in real firmware: the controller's state is counted in the image's RAM (.bss).
  static const fc::Config config{};
  static fc::FlightController controller(config);
  fc::Input input{};
  input.mode = fc::Mode::Pid1;
  input.arm = true;
  input.imu_fresh = true;
  input.estimate_fresh = true;
  input.waypoints_fresh = true;
  for (std::size_t i = 0; i < input.waypoints.body_m.size(); ++i) {
    // 2 m, 4 m, ... straight ahead on the body x axis.
    input.waypoints.body_m[i].x = cfn::fx::Q16::from_int(static_cast<std::int32_t>(2 * (i + 1)));
  }
  fc::Output output{};
  paint_stack();
  for (std::uint32_t k = 0; k < kSteps; ++k) {
    input.time_us = k * kStepUs;
    output = controller.step(input);
    g_motor_sink = g_motor_sink + output.motors[0].raw();
  }
  // The inputs never change (the vehicle "hangs" level at rest while the pilot asks to pitch
  // forward), so the attitude loop saturates and the mixer may stop the front pair: armed and
  // flying means at least one motor spins.
  bool motors_spin = false;
  for (const auto& motor : output.motors) {
    motors_spin = motors_spin || motor.raw() > 0;
  }
  if (output.telemetry.step_count != kSteps || !motors_spin || !output.telemetry.armed) {
    cfn_semihosting_write0("fc_image: FlightController did not fly the expected steps\n");
    return 1;
  }
  cfn_semihosting_write0("fc_image: FlightController stepped 1000 times, armed, motors spinning\n");
  write_number_line("fc_image: peak stack bytes (startup + main + step): ", peak_stack_bytes());
  return 0;
}
#else
int fly() {
  cfn_semihosting_write0("fc_image: no FlightController in the core yet; startup only\n");
  g_motor_sink = 0;
  return 0;
}
#endif

}  // namespace

int main() { return fly(); }
