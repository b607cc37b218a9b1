// The paper's eight environment conditions of the onboard camera.
#pragma once

#include <array>
#include <stdexcept>
#include <string>
#include <string_view>

namespace cfn::render {

// Bad input to the render library (a parameter, a scene field or a condition name). The message
// names the struct and field (or the option) that is wrong.
class RenderError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

enum class Condition {
  grass,     // default: mown stripes, pitch lines, clear sky, high sun
  grass_hd,  // a richer, higher-detail grass texture and cloudy sky
  mud,       // brown muddy field with puddles, overcast
  snow,      // snow-covered field, pale sky
  fog,       // grass in thick fog (blending with depth, visibility ~25 m)
  rain,      // wet dark grass, grey sky, haze and seeded rain streaks
  sunrise,   // low warm sun in the east, orange sky, long shadows, strong face contrast
  night,     // dark field and sky, lit (emissive) gates and marker tips, stadium lights
};

inline constexpr std::array<Condition, 8> kAllConditions = {
    Condition::grass, Condition::grass_hd, Condition::mud,     Condition::snow,
    Condition::fog,   Condition::rain,     Condition::sunrise, Condition::night};

// The name used in files and on the command line: "grass", "grass-hd", "mud", "snow", "fog",
// "rain", "sunrise", "night".
std::string_view condition_name(Condition c);

// Inverse of condition_name(); throws RenderError listing the valid names otherwise.
Condition parse_condition(std::string_view name);

}  // namespace cfn::render
