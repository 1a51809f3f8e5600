#include <cmath>

#include "spinroll/sim/earth.hpp"
#include "spinroll/sim/simulator.hpp"

namespace spinroll::sim {

std::optional<io::Error> reference_fields(const Scenario& s, const std::string& default_wmm_file,
                                          ReferenceFields& fields) {
  const GeodeticPosition position{s.site.latitude_deg, s.site.longitude_deg, s.site.height_m};
  const Eigen::Matrix3d R = ned_to_reference(s.site.axis_azimuth_deg, s.site.axis_elevation_deg);
  fields.gravity_m_s2 = R * normal_gravity_ned_m_s2(position);
  const auto& m = s.magnetometer;
  if (m.field_source == MagnetometerModel::FieldSource::explicit_vector) {
    fields.magnetic = Eigen::Vector3d(m.field[0], m.field[1], m.field[2]);
    return std::nullopt;
  }
  const std::string& file = m.wmm_file.empty() ? default_wmm_file : m.wmm_file;
  MagneticFieldModel model;
  if (auto e = MagneticFieldModel::load_cof(file, model)) return e;
  const MagneticField b = model.field(s.site.decimal_year, position);
  if (!std::isfinite(b.f_nT)) {
    io::Error e;
    e.file = file;
    e.message = "the magnetic model gives no field at the scenario's site";
    return e;
  }
  fields.magnetic = R * (b.ned_nT() * m.unit_per_nT);
  return std::nullopt;
}

}  // namespace spinroll::sim
