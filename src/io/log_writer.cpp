#include "spinroll/io/log_writer.hpp"

#include <cmath>

#include "spinroll/io/number_format.hpp"

namespace spinroll::io {

void append_log_header(std::string& out, const std::vector<Channel>& columns) {
  out += 't';
  for (const Channel c : columns) {
    out += ',';
    out += channel_name(c);
  }
  out += '\n';
}

void append_log_row(std::string& out, const LogRow& row, const std::vector<Channel>& columns) {
  append_shortest(out, row.t_s);
  for (const Channel c : columns) {
    out += ',';
    if (!row.has(c)) continue;
    switch (c) {
      case Channel::encoder:
        append_fixed(out, std::round(row[c]), 0);
        break;
      case Channel::roll_true:
        append_fixed(out, row[c], 12);
        break;
      default:
        append_fixed(out, row[c], 9);
        break;
    }
  }
  out += '\n';
}

}  // namespace spinroll::io
