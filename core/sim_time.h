#pragma once
// SimTime: an integer count of microseconds since the scenario epoch, so that
// multi-rate scheduling is exact. Physics converts to double seconds.

#include <cmath>
#include <compare>
#include <cstdint>

namespace trnsim {

class SimTime {
 public:
  constexpr SimTime() = default;
  static constexpr SimTime FromMicroseconds(int64_t t_us) { return SimTime(t_us); }
  /// Rounds to the nearest microsecond.
  static SimTime FromSeconds(double t_s) {
    return SimTime(static_cast<int64_t>(std::llround(t_s * 1e6)));
  }
  /// The period of a rate in Hz, rounded to the nearest microsecond.
  static SimTime PeriodOfRate(double rate_hz) { return FromSeconds(1.0 / rate_hz); }

  constexpr int64_t us() const { return t_us_; }
  constexpr double seconds() const { return static_cast<double>(t_us_) * 1e-6; }

  constexpr auto operator<=>(const SimTime&) const = default;
  constexpr SimTime operator+(SimTime o) const { return SimTime(t_us_ + o.t_us_); }
  constexpr SimTime operator-(SimTime o) const { return SimTime(t_us_ - o.t_us_); }
  constexpr SimTime& operator+=(SimTime o) {
    t_us_ += o.t_us_;
    return *this;
  }

 private:
  constexpr explicit SimTime(int64_t t_us) : t_us_(t_us) {}
  int64_t t_us_ = 0;
};

}  // namespace trnsim
