#include "output_text.h"

namespace climb::scenarios::internal {

std::string CsvField(const std::string& s) {
  if (s.find_first_of(",\"\n\r") == std::string::npos) return s;
  std::string out = "\"";
  for (char c : s) out += c == '"' ? std::string("\"\"") : std::string(1, c);
  return out + "\"";
}

std::string NullReasonsField(
    const std::vector<std::pair<std::string, std::string>>& empty_cells) {
  // the reasons in order of first appearance, each with its columns
  std::vector<std::pair<std::string, std::string>> groups;  // reason, columns
  for (const auto& [column, reason] : empty_cells) {
    auto it = groups.begin();
    while (it != groups.end() && it->first != reason) ++it;
    if (it == groups.end()) {
      groups.emplace_back(reason, column);
    } else {
      it->second += ", " + column;
    }
  }
  std::string cell;
  for (const auto& [reason, columns] : groups) {
    cell += (cell.empty() ? "" : "; ") + columns + ": " + reason;
  }
  return CsvField(cell);
}

std::string GpString(const std::string& s) {
  std::string out = "'";
  for (char c : s) out += c == '\'' ? std::string("''") : std::string(1, c);
  return out + "'";
}

}  // namespace climb::scenarios::internal
