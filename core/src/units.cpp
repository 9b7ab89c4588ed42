#include "wpca/core/units.hpp"

namespace wpca::units {

double si_scale(Unit unit) {
  switch (unit) {
    case Unit::Centimetre: return 0.01;
    case Unit::Millimetre: return 0.001;
    case Unit::Degree: return kPi / 180.0;
    case Unit::None:
    case Unit::Metre:
    case Unit::Radian: return 1.0;
  }
  return 1.0;
}

bool is_length(Unit u) { return u == Unit::Metre || u == Unit::Centimetre || u == Unit::Millimetre; }
bool is_angle(Unit u) { return u == Unit::Degree || u == Unit::Radian; }

const char* symbol(Unit unit) {
  switch (unit) {
    case Unit::None: return "";
    case Unit::Metre: return "m";
    case Unit::Centimetre: return "cm";
    case Unit::Millimetre: return "mm";
    case Unit::Degree: return "deg";
    case Unit::Radian: return "rad";
  }
  return "";
}

}  // namespace wpca::units
