// node_image_stm32h743: the complete flight controller node (core, node, the int8 perception
// CNN and CFN with their weights) linked against the STM32H743 memory map
// (toolchain/stm32h743.ld), so the link check reports what a real board must hold. main()
// feeds one step of every input (camera frame through perception, CFN pilot) so that
// --gc-sections keeps exactly what flying reaches. Linked, not run (see the linker script).
#include <cstdint>

#include "firmware/node/fc_node.hpp"

extern "C" int __aeabi_atexit(void*, void (*)(void*), void*);  // the ABI's, declared for -Wmissing-declarations
int main();
extern "C" int __aeabi_atexit(void*, void (*)(void*), void*) { return 0; }  // firmware never exits

namespace {
cfn::node::FcNode* g_node = nullptr;
volatile std::int32_t g_motor_sink = 0;
}  // namespace

int main() {
  static cfn::node::FcNode node{cfn::fc::Config{}};
  g_node = &node;
  cfn::proto::ModeCommand mode;
  mode.arm = true;
  mode.pilot = cfn::proto::PilotKind::Cfn;
  mode.waypoint_source = cfn::proto::WaypointSource::Perception;
  node.on_message(mode);
  static cfn::proto::CameraFrame frame;
  node.on_message(frame);
  node.on_message(cfn::proto::Imu{});
  node.on_message(cfn::proto::StateEstimate{});
  cfn::proto::ClockTick tick;
  tick.step = 0;
  tick.time_us = 0;
  const cfn::node::Answer* a = g_node->on_clock(tick);  // the tick names no inputs: it steps
  if (a == nullptr) return 2;
  g_motor_sink = a->motors.motor_q16[0];
  return a->motors.motor_q16[0] != 0 ? 0 : 1;
}
