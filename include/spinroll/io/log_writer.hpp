// Writes sensor logs (docs/formats.md section 2) from LogRow values.
#pragma once

#include <string>
#include <vector>

#include "spinroll/io/sensor_log.hpp"

namespace spinroll::io {

/// "t,<columns...>\n".
void append_log_header(std::string& out, const std::vector<Channel>& columns);
/// One row; a channel the row does not have is an empty cell.
void append_log_row(std::string& out, const LogRow& row, const std::vector<Channel>& columns);

}  // namespace spinroll::io
