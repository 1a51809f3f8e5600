#include "spinroll/estimation/segments.hpp"

#include <algorithm>
#include <cstdio>

namespace spinroll {

std::string describe_segments(const std::vector<Segment>& segments, std::size_t not_kept,
                              std::size_t listed) {
  std::string list;
  for (std::size_t i = 0; i < segments.size() && i < listed; ++i) {
    const Segment& g = segments[i];
    char text[160];
    std::snprintf(text, sizeof text, "%s%s %.6g-%.6g s", i == 0 ? "" : ", ",
                  std::string(to_string(g.kind)).c_str(), g.begin_s, g.end_s);
    list += text;
    if (g.kind == SegmentKind::spinning) {
      std::snprintf(text, sizeof text, " (%.4g turns, mean %.4g rad/s)", g.turns,
                    g.mean_rate_rad_s());
      list += text;
    }
  }
  const std::size_t more = segments.size() - std::min(segments.size(), listed) + not_kept;
  if (more > 0) list += ", and " + std::to_string(more) + " more";
  return list;
}

}  // namespace spinroll
