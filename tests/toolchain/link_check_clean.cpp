// A clean object for the link check's self-test: integer arithmetic only, so the check must
// accept it (a check that rejects everything proves nothing).
#include <cstdint>

std::int32_t link_check_clean_scale(std::int32_t value, std::int32_t gain_q16) {
  return static_cast<std::int32_t>((static_cast<std::int64_t>(value) * gain_q16) >> 16);
}
