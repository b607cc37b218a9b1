// The pilots the flight controller can fly with, chosen through a table of function pointers
// (Crazyflie controller style) instead of an if-chain.
//
// The CFN slot is a NetworkLink: a function pointer plus the caller-owned network state it runs
// on. Until a network is linked (step == nullptr) the slot answers Unavailable, and the caller
// must fall back (the FlightController falls back to PID1 and flags it in telemetry).
#pragma once

#include <cstdint>

#include "firmware/core/control/sticks.hpp"
#include "firmware/core/pilot/racing_pilot.hpp"

namespace cfn::pilot {

enum class PilotStatus : std::uint8_t { Ok, Unavailable };

// A network pilot: writes sticks and returns Ok, or returns Unavailable (sticks untouched).
using NetworkPilotFn = PilotStatus (*)(void* network, const PilotInput& input, ctl::Sticks& sticks);

struct NetworkLink {
  NetworkPilotFn step = nullptr;
  void* network = nullptr;  // caller-owned state (weights, arena), passed back to step
};

struct PilotBank {
  RacingPilotGains pid1 = default_pid1_gains();
  RacingPilotGains pid2 = default_pid2_gains();
  NetworkLink cfn;
};

enum class PilotId : std::uint8_t { Pid1, Pid2, Cfn };
inline constexpr std::size_t kPilotCount = 3;

using PilotFn = PilotStatus (*)(const PilotBank& bank, const PilotInput& input, ctl::Sticks& sticks);

// The table entry for a pilot.
PilotFn pilot_for(PilotId id);

}  // namespace cfn::pilot
