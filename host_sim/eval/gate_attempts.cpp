#include "host_sim/eval/gate_attempts.hpp"

#include <cctype>
#include <fstream>
#include <sstream>
#include <vector>

namespace cfn::eval {
namespace {

std::vector<std::string> split(const std::string& s, char sep) {
  std::vector<std::string> parts;
  std::string part;
  std::istringstream in(s);
  while (std::getline(in, part, sep)) parts.push_back(part);
  if (!s.empty() && s.back() == sep) parts.emplace_back();
  return parts;
}

bool all_digits(const std::string& s) {
  if (s.empty()) return false;
  for (char c : s)
    if (!std::isdigit(static_cast<unsigned char>(c))) return false;
  return true;
}

}  // namespace

GateAttempts& GateAttempts::operator+=(const GateAttempts& o) {
  for (auto [mine, theirs] : {std::pair{&after_start, &o.after_start}, std::pair{&after_pass, &o.after_pass},
                              std::pair{&after_reset, &o.after_reset}}) {
    mine->attempts += theirs->attempts;
    mine->passed += theirs->passed;
  }
  return *this;
}

GateAttempts count_gate_attempts(std::istream& log, const std::string& where) {
  std::string line;
  int n = 1;
  if (!std::getline(log, line)) throw GateAttemptsError(where + ": empty, not a flight log");
  const std::vector<std::string> header = split(line, ',');
  std::size_t event_column = header.size();
  for (std::size_t i = 0; i < header.size(); ++i)
    if (header[i] == "event") event_column = i;
  if (event_column == header.size()) throw GateAttemptsError(where + ":1: no 'event' column, not a flight log");

  GateAttempts counts;
  GateAttempts::Count* current = &counts.after_start;  // the attempt under way
  while (std::getline(log, line)) {
    ++n;
    if (line.rfind("# incomplete", 0) == 0)
      throw GateAttemptsError(where + ":" + std::to_string(n) + ": the log says it is incomplete (" + line + ")");
    if (line.empty() || line[0] == '#') continue;
    const std::vector<std::string> fields = split(line, ',');
    if (fields.size() != header.size())
      throw GateAttemptsError(where + ":" + std::to_string(n) + ": " + std::to_string(fields.size()) + " fields, the header has " +
                              std::to_string(header.size()));
    if (fields[event_column].empty()) continue;
    for (std::string event : split(fields[event_column], ';')) {
      if (event.rfind("finish:", 0) == 0) event.erase(0, 7);
      const bool pass = event.rfind("pass:", 0) == 0, miss = event.rfind("miss:", 0) == 0;
      if (!pass && !miss) continue;  // "crash" and the like end no attempt
      if (!all_digits(event.substr(5)))
        throw GateAttemptsError(where + ":" + std::to_string(n) + ": gate event '" + event + "' names no gate number");
      ++current->attempts;
      current->passed += pass ? 1 : 0;
      current = pass ? &counts.after_pass : &counts.after_reset;
    }
  }
  return counts;
}

GateAttempts count_gate_attempts(const std::filesystem::path& flight_log) {
  std::ifstream in(flight_log, std::ios::binary);
  if (!in) throw GateAttemptsError(flight_log.string() + ": cannot read the flight log");
  return count_gate_attempts(in, flight_log.string());
}

std::string track_family(const std::string& track) {
  const std::vector<std::string> parts = split(track, '-');
  std::string family;
  for (const std::string& p : parts) {
    if (all_digits(p)) return family.empty() ? track : family;
    family += (family.empty() ? "" : "-") + p;
  }
  return track;
}

}  // namespace cfn::eval
