#include "perception/tracker/tracked_pose.hpp"

#include <cmath>
#include <fstream>
#include <iomanip>
#include <limits>
#include <sstream>

namespace brids::perception {

const char* ToString(EntityKind kind) { return kind == EntityKind::kRobot ? "ROBOT" : "INSECT"; }

const char* ToString(TrackState state) {
  switch (state) {
    case TrackState::kMeasured:
      return "MEASURED";
    case TrackState::kPredicted:
      return "PREDICTED";
    case TrackState::kLost:
      return "LOST";
    case TrackState::kTruth:
      return "TRUTH";
  }
  return "?";
}

void WritePoseCsvHeader(std::ostream& out) {
  out << "frame,entity_id,kind,x_mm,y_mm,theta_rad,quality,state\n";
}

void WritePoseRows(std::ostream& out, std::int64_t frame, const std::vector<TrackedPose>& poses) {
  for (const TrackedPose& p : poses) {
    out << frame << ',' << p.entity_id << ',' << ToString(p.kind) << ',' << std::fixed
        << std::setprecision(3) << p.pose.position.x() << ',' << p.pose.position.y() << ','
        << std::setprecision(6) << p.pose.theta << ',' << std::setprecision(3) << p.quality << ','
        << ToString(p.state) << '\n';
  }
}

std::vector<PoseRow> ReadPoseCsv(const std::filesystem::path& file) {
  std::ifstream in(file);
  if (!in) throw std::runtime_error(file.string() + ": cannot open pose CSV");
  std::vector<PoseRow> rows;
  std::string line;
  int line_no = 0;
  auto fail = [&](const std::string& why) {
    throw std::runtime_error(file.string() + ":" + std::to_string(line_no) + ": " + why);
  };
  while (std::getline(in, line)) {
    ++line_no;
    if (line_no == 1 || line.empty()) continue;
    std::vector<std::string> cells;
    std::stringstream ss(line);
    std::string cell;
    while (std::getline(ss, cell, ',')) cells.push_back(cell);
    if (cells.size() != 8) fail("expected 8 columns, got " + std::to_string(cells.size()));
    PoseRow r;
    try {
      r.frame = std::stoll(cells[0]);
      r.pose.entity_id = static_cast<std::uint32_t>(std::stoul(cells[1]));
      auto num = [](const std::string& s) {
        return s == "nan" || s == "-nan" ? std::numeric_limits<double>::quiet_NaN() : std::stod(s);
      };
      r.pose.pose.position = {num(cells[3]), num(cells[4])};
      r.pose.pose.theta = num(cells[5]);
      r.pose.quality = num(cells[6]);
    } catch (const std::exception&) {
      fail("not a number");
    }
    if (cells[2] == "ROBOT") {
      r.pose.kind = EntityKind::kRobot;
    } else if (cells[2] == "INSECT") {
      r.pose.kind = EntityKind::kInsect;
    } else {
      fail("kind must be ROBOT or INSECT, got '" + cells[2] + "'");
    }
    const std::string& st = cells[7];
    if (st == "MEASURED") {
      r.pose.state = TrackState::kMeasured;
    } else if (st == "PREDICTED") {
      r.pose.state = TrackState::kPredicted;
    } else if (st == "LOST") {
      r.pose.state = TrackState::kLost;
    } else if (st == "TRUTH") {
      r.pose.state = TrackState::kTruth;
    } else {
      fail("unknown state '" + st + "'");
    }
    rows.push_back(r);
  }
  return rows;
}

}  // namespace brids::perception
