// A race's gate attempts by what came before them, read back from its flight log: the race's
// start, a pass (an attempt in flight) or a reset at a missed gate (a restart from rest at that
// gate). An attempt ends at the next gate's pass or miss (the finish's included). On predicted
// waypoints PID2 loses most of its gates in the restarts (docs/training.md, "Where PID2 loses
// its gates"); `cfn eval attempts DIR` prints these counts for every policy of an eval.
#pragma once

#include <filesystem>
#include <istream>
#include <stdexcept>
#include <string>

namespace cfn::eval {

class GateAttemptsError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct GateAttempts {
  struct Count {
    int attempts = 0, passed = 0;
  };
  Count after_start, after_pass, after_reset;
  GateAttempts& operator+=(const GateAttempts& other);
};

// Reads a flight log (the CSV of flight_log.hpp, its header naming an `event` column; events of
// one row are joined by ';'). Throws GateAttemptsError naming `where` and the line: no event
// column, a gate event that is neither a pass nor a miss of a numbered gate, or a log that says
// it is incomplete.
GateAttempts count_gate_attempts(std::istream& log, const std::string& where);
GateAttempts count_gate_attempts(const std::filesystem::path& flight_log);

// The family of a track, its name up to the first all-digit part: "gen-val-03-loop" -> "gen-val",
// "train-01-rounded-rectangle" -> "train"; a name with no such part is its own family.
std::string track_family(const std::string& track);

}  // namespace cfn::eval
