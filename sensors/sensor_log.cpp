#include "sensors/sensor_log.h"

#include "core/output.h"

namespace trnsim {

AltimeterLog::AltimeterLog(const std::filesystem::path& path)
    : file_(std::make_unique<AtomicOutputFile>(path)) {
  file_->stream() << kHeader << '\n';
}
AltimeterLog::~AltimeterLog() = default;

void AltimeterLog::Append(const AltimeterSample& s) {
  file_->stream() << FormatDouble(s.t.seconds()) << ',' << (s.valid ? 1 : 0) << ','
                  << FormatDouble(s.truth_range_m) << ',' << FormatDouble(s.measured_range_m) << ','
                  << FormatDouble(s.truth_height_m) << '\n';
  ++rows_;
}

void AltimeterLog::Commit() { file_->Commit(); }

VelocimeterLog::VelocimeterLog(const std::filesystem::path& path)
    : file_(std::make_unique<AtomicOutputFile>(path)) {
  file_->stream() << kHeader << '\n';
}
VelocimeterLog::~VelocimeterLog() = default;

void VelocimeterLog::Append(const VelocimeterSample& s) {
  std::ofstream& out = file_->stream();
  out << FormatDouble(s.t.seconds()) << ',' << (s.valid ? 1 : 0);
  for (int i = 0; i < 3; ++i) out << ',' << FormatDouble(s.truth_enu_mps[i]);
  for (int i = 0; i < 3; ++i) out << ',' << FormatDouble(s.measured_enu_mps[i]);
  out << '\n';
  ++rows_;
}

void VelocimeterLog::Commit() { file_->Commit(); }

}  // namespace trnsim
