#pragma once

// Text that several of climbsim's output files share. CSV files
// (summary.csv, metrics.csv) are written one way: a field is quoted when it
// holds a separator, a quote or a line break; a value with nothing to
// measure is an empty cell, and the row's last column, null_reasons, says
// why each empty cell is empty. Gnuplot scripts quote their strings with
// GpString.

#include <string>
#include <utility>
#include <vector>

namespace climb::scenarios::internal {

/// `s` as one CSV field.
std::string CsvField(const std::string& s);

/// The null_reasons cell of a row from its empty cells as (column, reason):
/// the columns that share a reason listed together, in the order of their
/// first appearance, e.g. "rate, ci95_lo, ci95_hi: no run of this model
/// source; planning_median_s: no run records a planning time". "" when
/// no cell is empty. Already a CSV field (quoted when it needs to be).
std::string NullReasonsField(
    const std::vector<std::pair<std::string, std::string>>& empty_cells);

/// `s` as a single-quoted gnuplot string ('' is a quote there).
std::string GpString(const std::string& s);

}  // namespace climb::scenarios::internal
