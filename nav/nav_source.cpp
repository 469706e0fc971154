#include "nav/nav_source.h"

namespace trnsim {

std::string NavModeToString(NavMode mode) {
  return mode == NavMode::kPerfect ? "perfect" : "filter";
}

bool StringToNavMode(std::string_view name, NavMode* mode) {
  if (name == "perfect") {
    *mode = NavMode::kPerfect;
    return true;
  }
  if (name == "filter") {
    *mode = NavMode::kFilter;
    return true;
  }
  return false;
}

}  // namespace trnsim
