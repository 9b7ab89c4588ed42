#pragma once
// Units of the WP language and their SI conversion: lengths to metres,
// angles to radians. Shared by the compiler, the simulator and services.

#include <numbers>

namespace wpca::units {

enum class Unit { None, Metre, Centimetre, Millimetre, Degree, Radian };

inline constexpr double kPi = std::numbers::pi;

// Multiply a number written in `unit` by this to get metres or radians
// (1 for None, Metre and Radian).
[[nodiscard]] double si_scale(Unit unit);
[[nodiscard]] bool is_length(Unit unit);
[[nodiscard]] bool is_angle(Unit unit);
// The SI unit's symbol or the written one: "m", "cm", "mm", "deg", "rad", "".
[[nodiscard]] const char* symbol(Unit unit);

[[nodiscard]] constexpr double deg_to_rad(double deg) { return deg * kPi / 180.0; }
[[nodiscard]] constexpr double rad_to_deg(double rad) { return rad * 180.0 / kPi; }

}  // namespace wpca::units
