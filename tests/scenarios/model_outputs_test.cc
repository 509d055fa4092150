// The model stage's files (WriteModelOutputs): metrics.csv, the figures'
// gnuplot scripts, report.json's evaluation and the printed summary, for
// models whose errors are known by construction.
#include <fmt/format.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include "scenarios/process.h"
#include "scenarios/stages.h"

namespace climb::scenarios {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

// metrics.csv writes 6 decimals: half a unit in the last place
constexpr double kCsvDecimals = 0.5e-6;
// gnuplot's table prints 6 significant digits ("%g"): a relative error of
// at most 5e-6, on top of the CSV's own rounding
constexpr double kTableDigits = 5e-6;

models::Member M(const std::string& id, Eigen::Vector3d a, Eigen::Vector3d b,
                 double r = 0.03) {
  return models::Member{id, a, b, r};
}

// three true members, in an order that is not alphabetical
models::Truss Truth() {
  models::Truss t;
  t.members = {M("post", {0, 0, 0}, {0, 0, 2}),
               M("beam", {0, 0, 2.1}, {1.5, 0, 2.1}),
               M("brace", {0, 1, 0}, {1.5, 1, 1.5})};
  return t;
}

// the initial model misses the beam: the post 0.4 m short (20%), the brace
// exact but 5 mm too thick. TEM misses the brace: the post 10 mm short
// (0.5%), the beam 10 mm beside its axis.
Modelled KnownModels() {
  Modelled m;
  m.initial.members = {M("i0", {0, 0, 0.2}, {0, 0, 1.8}),
                       M("i1", {0, 1, 0}, {1.5, 1, 1.5}, 0.035)};
  m.tem.members = {M("t0", {0, 0, 0.01}, {0, 0, 2}),
                   M("t1", {0, 0.01, 2.1}, {1.5, 0.01, 2.1})};
  m.tem.merged_from = {{"i0"}, {"i1"}};  // one entry per TEM member
  m.initial_eval = tem::Evaluate(Truth(), m.initial.members, nullptr,
                                 tem::EvaluationOptions{});
  m.tem_eval =
      tem::Evaluate(Truth(), m.tem.members, nullptr, tem::EvaluationOptions{});
  return m;
}

fs::path TempDir(const std::string& name) {
  const fs::path dir = fs::temp_directory_path() /
                       fmt::format("climb_model_outputs_{}_{}", getpid(), name);
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

std::string ReadFile(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

// the fields of one CSV line (quoted fields unquoted)
std::vector<std::string> CsvFields(const std::string& line) {
  std::vector<std::string> fields(1);
  bool quoted = false;
  for (size_t i = 0; i < line.size(); ++i) {
    const char c = line[i];
    if (quoted && c == '"' && i + 1 < line.size() && line[i + 1] == '"') {
      fields.back() += '"';
      ++i;
    } else if (c == '"') {
      quoted = !quoted;
    } else if (c == ',' && !quoted) {
      fields.emplace_back();
    } else {
      fields.back() += c;
    }
  }
  return fields;
}

// metrics.csv as rows of column -> cell, in file order
std::vector<std::map<std::string, std::string>> ReadCsv(const fs::path& path) {
  std::istringstream in(ReadFile(path));
  std::string line;
  std::getline(in, line);
  const std::vector<std::string> header = CsvFields(line);
  std::vector<std::map<std::string, std::string>> rows;
  while (std::getline(in, line)) {
    const std::vector<std::string> fields = CsvFields(line);
    EXPECT_EQ(fields.size(), header.size()) << line;
    std::map<std::string, std::string>& row = rows.emplace_back();
    for (size_t k = 0; k < header.size() && k < fields.size(); ++k)
      row[header[k]] = fields[k];
  }
  return rows;
}

// a cell as a number; none for an empty cell
std::optional<double> Number(const std::string& cell) {
  if (cell.empty()) return std::nullopt;
  return std::stod(cell);
}

TEST(ModelOutputs, MetricsCsvHoldsKnownErrorsAndEmptyCellsWithReasons) {
  const fs::path dir = TempDir("csv");
  WriteModelOutputs(dir, KnownModels(), ModellingConfig{}, CloudInfo{});
  const auto rows = ReadCsv(dir / "metrics.csv");
  ASSERT_EQ(rows.size(), 3u);
  EXPECT_EQ(rows[0].at("member"), "post");
  EXPECT_EQ(rows[1].at("member"), "beam");
  EXPECT_EQ(rows[2].at("member"), "brace");
  const auto near = [](const std::string& cell, double expected) {
    const std::optional<double> v = Number(cell);
    ASSERT_TRUE(v) << "empty cell, expected " << expected;
    EXPECT_NEAR(*v, expected, kCsvDecimals);
  };
  near(rows[0].at("true_length"), 2.0);
  near(rows[0].at("initial_length"), 1.6);
  near(rows[0].at("initial_relative_length_error"), 20.0);  // %
  near(rows[0].at("tem_length"), 1.99);
  near(rows[0].at("tem_relative_length_error"), 0.5);
  near(rows[1].at("tem_midpoint_error"), 10.0);  // mm
  near(rows[1].at("tem_length"), 1.5);
  near(rows[2].at("initial_radius_error"), 5.0);  // mm
  near(rows[2].at("initial_axis_angle"), 0.0);
  // what a model did not match is an empty cell, never 0, and the row says
  // why
  for (const char* column : {"initial_length", "initial_midpoint_error",
                             "initial_radius_error", "initial_axis_angle"})
    EXPECT_EQ(rows[1].at(column), "") << column;
  for (const char* column : {"tem_length", "tem_relative_length_error"})
    EXPECT_EQ(rows[2].at(column), "") << column;
  EXPECT_EQ(rows[0].at("null_reasons"), "");
  EXPECT_EQ(rows[1].at("null_reasons"),
            "initial_length, initial_relative_length_error, "
            "initial_midpoint_error, initial_axis_angle, initial_radius_error: "
            "no modelled member matches it");
  fs::remove_all(dir);
}

// one curve of gnuplot's table output: its points as x -> y (undefined
// points, which draw no bar, left out; gnuplot lists some of them, not all)
struct Curve {
  std::string title;  // "" for notitle
  std::map<int, double> points;
};

std::vector<Curve> ReadTable(const fs::path& path) {
  std::vector<Curve> curves;
  std::istringstream in(ReadFile(path));
  std::string line;
  while (std::getline(in, line)) {
    if (line.rfind("# Curve title: ", 0) == 0) {
      curves.back().title = line.substr(16, line.size() - 17);  // unquoted
    } else if (line.rfind("# Curve ", 0) == 0) {
      curves.emplace_back();
    } else if (!line.empty() && line[0] != '#') {
      std::istringstream point(line);
      double x = 0, y = 0;
      std::string type;
      point >> x >> y >> type;
      if (type != "u")
        curves.back().points[static_cast<int>(std::lround(x))] = y;
    }
  }
  return curves;
}

// the labels of `set xtics ('a' 0, 'b' 1, ...)`, checked to sit at 0, 1, ...
std::vector<std::string> TickLabels(const std::string& script) {
  const size_t at = script.find("set xtics (");
  EXPECT_NE(at, std::string::npos) << script;
  std::vector<std::string> labels;
  if (at == std::string::npos) return labels;
  std::istringstream tics(
      script.substr(at + 11, script.find(')', at) - at - 11));
  std::string entry;
  while (std::getline(tics, entry, ',')) {
    const size_t open = entry.find('\'');
    const size_t close = entry.rfind('\'');
    EXPECT_EQ(std::stoi(entry.substr(close + 1)),
              static_cast<int>(labels.size()))
        << entry;
    labels.push_back(entry.substr(open + 1, close - open - 1));
  }
  return labels;
}

TEST(ModelOutputs, EveryFigurePlotsMetricsCsvUnderItsMember) {
  if (FindProgram("gnuplot").empty())
    GTEST_SKIP() << "gnuplot is not installed (Debian package gnuplot-nox)";
  const fs::path dir = TempDir("figures");
  WriteModelOutputs(dir, KnownModels(), ModellingConfig{}, CloudInfo{});
  const auto rows = ReadCsv(dir / "metrics.csv");
  const json report = json::parse(ReadFile(dir / "report.json"));
  ASSERT_EQ(report["figures"].size(), 5u) << report["figures"];
  for (const json& written : report["figures"]) {
    ASSERT_TRUE(written.is_string()) << written;  // drawn, not failed
    const std::string name =
        fs::path(written.get<std::string>()).stem().string();
    SCOPED_TRACE(name);
    // the figure's script is kept next to its PNG, and its groups are the
    // members in metrics.csv's order
    const fs::path script = dir / "figures" / (name + ".gp");
    ASSERT_TRUE(fs::exists(script));
    EXPECT_TRUE(fs::exists(dir / "figures" / (name + ".png")));
    EXPECT_EQ(TickLabels(ReadFile(script)),
              (std::vector<std::string>{"post", "beam", "brace"}));
    // gnuplot itself says what it draws: the script run with a table as
    // its output (bars in clause order: true for the length, initial, TEM)
    ProcessSpec table;
    table.argv = {"gnuplot", "-e",
                  "set table 'plotted.txt'; outfile='/dev/null'", name + ".gp"};
    table.working_dir = dir / "figures";
    ASSERT_TRUE(Succeeded(RunProcess(table)));
    const std::vector<Curve> curves =
        ReadTable(dir / "figures" / "plotted.txt");
    std::vector<std::string> columns = {"initial_" + name, "tem_" + name};
    if (name == "length") columns.insert(columns.begin(), "true_length");
    ASSERT_EQ(curves.size(), columns.size());
    for (size_t c = 0; c < columns.size(); ++c) {
      SCOPED_TRACE(columns[c]);
      // a bar exactly where metrics.csv has a value, of that value; no
      // bar (not a bar of 0) where its cell is empty
      std::map<int, double> expected;
      for (size_t k = 0; k < rows.size(); ++k) {
        if (auto v = Number(rows[k].at(columns[c]))) expected[k] = *v;
      }
      ASSERT_EQ(curves[c].points.size(), expected.size());
      for (const auto& [k, v] : expected) {
        ASSERT_TRUE(curves[c].points.count(k)) << "no bar for member " << k;
        EXPECT_NEAR(curves[c].points.at(k), v,
                    kTableDigits * std::abs(v) + kCsvDecimals)
            << "member " << rows[k].at("member");
      }
    }
  }
  fs::remove_all(dir);
}

TEST(ModelOutputs, AModelOfNothingHasNoMetricAndNoBar) {
  // the misread cloud of issue 16: no member modelled, none visible
  Modelled m;
  const tem::PointCloud empty;
  m.initial_eval = tem::Evaluate(Truth(), {}, &empty, tem::EvaluationOptions{});
  m.tem_eval = m.initial_eval;
  const fs::path dir = TempDir("empty");
  WriteModelOutputs(dir, m, ModellingConfig{}, CloudInfo{});
  const json report = json::parse(ReadFile(dir / "report.json"));
  const json& tem = report["evaluation"]["tem"];
  EXPECT_TRUE(tem["recall"].is_null());
  EXPECT_TRUE(tem["precision"].is_null());
  EXPECT_TRUE(tem["mean_length_error"].is_null());
  EXPECT_EQ(tem["null_reasons"]["precision"], "the model has no members");
  EXPECT_EQ(tem["null_reasons"]["mean_length_error"],
            "no true member was matched: the model has no members");
  EXPECT_TRUE(tem["members"][0]["length_error"].is_null());
  EXPECT_EQ(tem["members"][0]["null_reasons"]["length_error"],
            "no modelled member matches it (it is not visible in the cloud)");

  // the length figure draws the true lengths only and says why the models
  // have none; the error figures have nothing to draw and say so
  const json& figures = report["figures"];
  if (!figures.is_array()) GTEST_SKIP() << "gnuplot is not installed";
  EXPECT_EQ(figures[0], "figures/length.png");
  const std::string length = ReadFile(dir / "figures" / "length.gp");
  EXPECT_NE(length.find("keyentry with boxes lc rgb '#3070c0' title 'TEM: no "
                        "value (no true member was matched: the model has no "
                        "members)'"),
            std::string::npos)
      << length;
  for (size_t k = 1; k < figures.size(); ++k) {
    EXPECT_EQ(figures[k]["skipped"],
              "no value to draw: no true member was matched: the model has "
              "no members")
        << figures[k];
  }
  EXPECT_FALSE(fs::exists(dir / "figures" / "axis_angle.png"));

  // the printed summary: a dash and the reason, not 100% or 0 mm
  const std::string summary = ModelSummary(m);
  EXPECT_NE(summary.find(
                "  TEM      length error —, midpoint —, angle —, radius — (no "
                "true member was matched: the model has no members); recall "
                "— (no true member is visible in the cloud: none has 30 "
                "points within 10 mm of its surface, away from its ends by "
                "100 mm; the cloud is empty), "
                "precision — (the model has no members); 0 split, 0 merged\n"),
            std::string::npos)
      << summary;
  fs::remove_all(dir);
}

}  // namespace
}  // namespace climb::scenarios
