#pragma once
// The hand-off of measurements from the sensor models to the flight software.
// Models publish as they sample; at each flight-software step the bus
// delivers, in publication (time) order, every measurement up to that step to
// each subscriber.

#include <functional>
#include <vector>

#include "core/measurement.h"

namespace trnsim {

class MeasurementBus {
 public:
  using Subscriber = std::function<void(const Measurement&)>;
  void Subscribe(Subscriber subscriber) { subscribers_.push_back(std::move(subscriber)); }
  void Publish(Measurement m) { pending_.push_back(std::move(m)); }
  /// Delivers the pending measurements with t <= t_us to every subscriber
  /// (later ones stay pending).
  void DeliverUpTo(int64_t t_us) {
    size_t n = 0;
    while (n < pending_.size() && HeaderOf(pending_[n]).t.us() <= t_us) ++n;
    for (size_t i = 0; i < n; ++i) {
      for (const Subscriber& s : subscribers_) s(pending_[i]);
    }
    pending_.erase(pending_.begin(), pending_.begin() + static_cast<std::ptrdiff_t>(n));
    delivered_ += static_cast<long>(n);
  }
  size_t pending() const { return pending_.size(); }
  long delivered() const { return delivered_; }

 private:
  std::vector<Subscriber> subscribers_;
  std::vector<Measurement> pending_;
  long delivered_ = 0;
};

}  // namespace trnsim
