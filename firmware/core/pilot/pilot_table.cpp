#include "firmware/core/pilot/pilot_table.hpp"

#include <array>

namespace cfn::pilot {
namespace {

PilotStatus fly_pid1(const PilotBank& bank, const PilotInput& input, ctl::Sticks& sticks) {
  sticks = fly_racing_pilot(bank.pid1, input);
  return PilotStatus::Ok;
}

PilotStatus fly_pid2(const PilotBank& bank, const PilotInput& input, ctl::Sticks& sticks) {
  sticks = fly_racing_pilot(bank.pid2, input);
  return PilotStatus::Ok;
}

PilotStatus fly_cfn(const PilotBank& bank, const PilotInput& input, ctl::Sticks& sticks) {
  if (bank.cfn.step == nullptr) return PilotStatus::Unavailable;
  ctl::Sticks proposed{};
  const PilotStatus status = bank.cfn.step(bank.cfn.network, input, proposed);
  if (status == PilotStatus::Ok) sticks = ctl::clamp_sticks(proposed);
  return status;
}

constexpr std::array<PilotFn, kPilotCount> kPilots = {fly_pid1, fly_pid2, fly_cfn};
static_assert(static_cast<std::size_t>(PilotId::Cfn) + 1 == kPilotCount, "one table entry per PilotId");

}  // namespace

PilotFn pilot_for(PilotId id) { return kPilots[static_cast<std::size_t>(id)]; }

}  // namespace cfn::pilot
