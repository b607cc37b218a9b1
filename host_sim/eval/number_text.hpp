// A number written as text, read whole: the one parser of the eval library's text inputs (gain
// files, job files, the --truth-when spec). Each caller words its own error.
#pragma once

#include <cerrno>
#include <cstdlib>
#include <optional>
#include <string>

namespace cfn::eval {

// The double that is the whole of `s` (strtod's syntax, leading blanks allowed), or nullopt if
// `s` is empty, has anything after the number, or is out of double's range.
inline std::optional<double> parse_whole_double(const std::string& s) {
  errno = 0;
  char* end = nullptr;
  const double v = std::strtod(s.c_str(), &end);
  if (s.empty() || end != s.c_str() + s.size() || errno == ERANGE) return std::nullopt;
  return v;
}

}  // namespace cfn::eval
