#include "spinroll/io/error.hpp"

namespace spinroll::io {

std::string Error::to_string() const {
  std::string s = file.empty() ? std::string("<input>") : file;
  if (line > 0) {
    s += ':' + std::to_string(line);
    if (column > 0) s += ':' + std::to_string(column);
  }
  if (!column_name.empty()) s += " (column " + column_name + ')';
  s += ": ";
  s += message;
  return s;
}

}  // namespace spinroll::io
