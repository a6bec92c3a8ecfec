#include "idl/dds/qos_profiles.hpp"

#include <utility>

namespace brids::dds {

Qos::Qos() : qos_(dds_create_qos()) {}
Qos::~Qos() {
  if (qos_ != nullptr) dds_delete_qos(qos_);
}
Qos::Qos(Qos&& other) noexcept : qos_(std::exchange(other.qos_, nullptr)) {}
Qos& Qos::operator=(Qos&& other) noexcept {
  if (this != &other) {
    if (qos_ != nullptr) dds_delete_qos(qos_);
    qos_ = std::exchange(other.qos_, nullptr);
  }
  return *this;
}

std::string_view ProfileName(QosProfile profile) {
  switch (profile) {
    case QosProfile::kPose:
      return "pose";
    case QosProfile::kFrame:
      return "frame";
    case QosProfile::kTruth:
      return "truth";
    case QosProfile::kAction:
      return "action";
    case QosProfile::kControl:
      return "control";
    case QosProfile::kCommand:
      return "command";
    case QosProfile::kLatched:
      return "latched";
    case QosProfile::kTelemetry:
      return "telemetry";
  }
  return "?";
}

QosOptions WriterOptions(QosProfile profile, QosOptions options) {
  if (profile == QosProfile::kControl && options.history_depth == 0) {
    options.history_depth = 1;  // what a late joiner is handed: the current command only
  }
  const bool deep = profile != QosProfile::kControl && profile != QosProfile::kTelemetry;
  if (deep && options.history_depth == 0) {
    options.history_depth =
        profile == QosProfile::kLatched ? kLatchedWriterHistoryDepth : kWriterHistoryDepth;
  }
  return options;
}

Qos MakeQos(QosProfile profile, const QosOptions& options) {
  Qos qos;
  dds_qos_t* q = qos.get();
  const bool best_effort = profile == QosProfile::kTelemetry || options.best_effort;
  dds_qset_reliability(q, best_effort ? DDS_RELIABILITY_BEST_EFFORT : DDS_RELIABILITY_RELIABLE,
                       DDS_SECS(1));
  int32_t depth = profile == QosProfile::kCommand   ? 16
                  : profile == QosProfile::kControl ? kControlReaderDepth
                                                    : 1;
  if (options.history_depth > 0) depth = options.history_depth;
  dds_qset_history(q, DDS_HISTORY_KEEP_LAST, depth);
  const bool latched = profile == QosProfile::kControl || profile == QosProfile::kLatched;
  dds_qset_durability(q, latched ? DDS_DURABILITY_TRANSIENT_LOCAL : DDS_DURABILITY_VOLATILE);
  if (latched) {
    // The writer keeps the last sample of every instance for late joiners.
    dds_qset_durability_service(q, 0, DDS_HISTORY_KEEP_LAST, depth, DDS_LENGTH_UNLIMITED,
                                DDS_LENGTH_UNLIMITED, DDS_LENGTH_UNLIMITED);
  }
  dds_qset_liveliness(q, DDS_LIVELINESS_AUTOMATIC, options.liveliness_lease.count());
  if (!options.user_data.empty()) {
    dds_qset_userdata(q, options.user_data.data(), options.user_data.size());
  }
  if (profile == QosProfile::kPose && options.deadline.count() > 0) {
    dds_qset_deadline(q, options.deadline.count());
  }
  if (profile == QosProfile::kAction) {
    dds_qset_ownership(q, DDS_OWNERSHIP_EXCLUSIVE);
    dds_qset_ownership_strength(q, options.ownership_strength);
  }
  // Default lifecycle: a deleted writer disposes its instances.
  dds_qset_writer_data_lifecycle(q, true);
  return qos;
}

}  // namespace brids::dds
